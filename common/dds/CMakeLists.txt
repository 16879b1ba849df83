# vantage::dds: the DDS runtime (participant from XML profiles, typed writer/reader, wait loop,
# signals, status heartbeat, message validation and shared conversions, raw CDR samples). Only node
# code links it.
# vantage::dds_domain: domain ids reserved per host (no Fast DDS), for the launcher too.
add_library(vantage_dds_domain src/domain.cpp)
add_library(vantage::dds_domain ALIAS vantage_dds_domain)
target_include_directories(vantage_dds_domain PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vantage_dds_domain PRIVATE vantage::warnings)
set_target_properties(vantage_dds_domain PROPERTIES POSITION_INDEPENDENT_CODE ON)

# vantage::dds_security: the permission table and the governance / permissions documents
# (no Fast DDS), for the participant, the policy generator and the launcher.
add_library(vantage_dds_security src/security.cpp)
add_library(vantage::dds_security ALIAS vantage_dds_security)
target_include_directories(vantage_dds_security PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vantage_dds_security PUBLIC vantage::core PRIVATE fmt::fmt vantage::warnings)
set_target_properties(vantage_dds_security PROPERTIES POSITION_INDEPENDENT_CODE ON)

# vantage_security_policy: writes governance.xml and one permissions document per identity
# (deploy/security/make_identities.sh signs them).
add_executable(vantage_security_policy src/security_policy_main.cpp)
target_link_libraries(vantage_security_policy PRIVATE vantage::dds_security CLI11::CLI11 fmt::fmt vantage::warnings)

add_library(vantage_dds
  src/participant.cpp
  src/wait_loop.cpp
  src/status_publisher.cpp
  src/validate.cpp
  src/convert.cpp
  src/raw.cpp)
add_library(vantage::dds ALIAS vantage_dds)
target_include_directories(vantage_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vantage_dds
  PUBLIC vantage::dds_domain vantage::dds_security vantage::idl vantage::core vantage::geometry vantage::sensor_model fastrtps fastcdr Threads::Threads
  PRIVATE vantage::logging fmt::fmt vantage::warnings)
# The profiles are found from the source tree unless VANTAGE_DDS_PROFILES says otherwise.
target_compile_definitions(vantage_dds PRIVATE
  VANTAGE_DDS_DEFAULT_PROFILES="${VANTAGE_SOURCE_DIR}/config/dds/profiles.xml")
set_target_properties(vantage_dds PROPERTIES POSITION_INDEPENDENT_CODE ON)
