# Every third-party dependency, found once, exposed as imported targets.
# All come from Debian 12 packages (deploy/install_deps.sh).
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(octomap REQUIRED)
find_package(fcl REQUIRED)
find_package(embree 3 REQUIRED)
find_package(assimp REQUIRED)
find_package(urdfdom REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
# Node.js runs esbuild, which bundles the report's 3D view at build time, and the reference
# readers of the MCAP, system and browser tests (their npm packages: deploy/install_deps.sh).
find_program(VANTAGE_NODE_EXECUTABLE NAMES node nodejs REQUIRED)

# OMPL 1.5 on Debian gives variables only: wrap them.
find_package(ompl REQUIRED)
# An include guard, not a dependency check: OMPL itself is REQUIRED above; this keeps a second
# include() of this file from defining the wrapper twice.
if(NOT TARGET vantage_ompl)
  add_library(vantage_ompl INTERFACE)
  target_include_directories(vantage_ompl SYSTEM INTERFACE ${OMPL_INCLUDE_DIRS})
  target_link_libraries(vantage_ompl INTERFACE ${OMPL_LIBRARIES})
  add_library(vantage::ompl ALIAS vantage_ompl)
endif()

# OctoMap's config gives variables and targets; wrap them under one name.
add_library(vantage_octomap INTERFACE)
target_include_directories(vantage_octomap SYSTEM INTERFACE ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(vantage_octomap INTERFACE ${OCTOMAP_LIBRARIES})
add_library(vantage::octomap ALIAS vantage_octomap)

# PCL is heavy: only the registration core links it. Found lazily there
# (find_package(PCL ...) inside services/registration) to keep configure fast elsewhere.

if(VANTAGE_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(VANTAGE_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()
