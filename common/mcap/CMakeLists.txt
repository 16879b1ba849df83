# vantage::mcap: an MCAP writer and reader (https://mcap.dev/spec), zstd and lz4 chunks. No DDS.
add_library(vantage_mcap
  src/records.cpp
  src/format.cpp
  src/file.cpp
  src/writer.cpp
  src/reader.cpp
  src/reader_scan.cpp
  src/reader_messages.cpp
  src/verify.cpp
  src/verify_summary.cpp)
add_library(vantage::mcap ALIAS vantage_mcap)
target_include_directories(vantage_mcap PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vantage_mcap
  PUBLIC vantage::core
  PRIVATE fmt::fmt PkgConfig::ZSTD PkgConfig::LZ4 ZLIB::ZLIB vantage::warnings)
set_target_properties(vantage_mcap PROPERTIES POSITION_INDEPENDENT_CODE ON)
