# Ballast — flight-computer software for autonomous ballast-tank exploration and inspection.
# One top-level build. Each top-level folder is a library target; the link lines below
# enforce the dependency direction of DESIGN §2:
#   ballast::rt        -> the standard library, Linux
#   ballast::core      -> Eigen (shared value types: time, poses, frames, messages)
#   ballast::drivers   -> ballast::rt, ballast::core
#   ballast::mission   -> ballast::core, Eigen, OctoMap  (pure computation, no I/O)
#   ballast::app (src) -> everything above (programs, configuration, telemetry, simulator)
# tests/layering_check.cmake verifies the same rule on the #include lines.
cmake_minimum_required(VERSION 3.25)
project(ballast VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(BALLAST_WERROR "Treat compiler warnings as errors" OFF)
option(BALLAST_BUILD_TESTS "Build the test suite and benchmarks" ON)
# The aarch64 preset builds only what flies: rt, drivers, mission, the flight glue, ballast-fc and the
# unit tests of those; the simulator, ground station and HIL emulators stay host programs.
option(BALLAST_FLIGHT_ONLY "Build only the flight program, its libraries and their unit tests" OFF)
set(BALLAST_HOST_ONLY_AREAS "sim|sitl|ground|wire|autonomy")  # src/ folders and test areas left out of flight-only builds
set(BALLAST_SANITIZE "" CACHE STRING "Sanitizers to enable (e.g. address,undefined or thread)")
set(BALLAST_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Reference data (Ouster captures, TSPLIB) read by tests and benchmarks")

# ---- warnings and sanitizers, applied to our targets only ------------------------------------
add_library(ballast_warnings INTERFACE)
target_compile_options(ballast_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wconversion -Wshadow -Wnon-virtual-dtor -Wold-style-cast
  -Wcast-align -Wnull-dereference -Wdouble-promotion -Wimplicit-fallthrough
  $<$<BOOL:${BALLAST_WERROR}>:-Werror>)
if(BALLAST_SANITIZE)
  target_compile_options(ballast_warnings INTERFACE -fsanitize=${BALLAST_SANITIZE} -fno-omit-frame-pointer
                         -fno-sanitize-recover=all)
  target_link_options(ballast_warnings INTERFACE -fsanitize=${BALLAST_SANITIZE})
endif()

# ---- dependencies: Debian packages only, nothing downloaded, nothing vendored -----------------
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(octomap REQUIRED)
find_package(dynamicEDT3D REQUIRED)
find_package(CycloneDDS REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(embree 3 REQUIRED)      # simulator ray casting
find_package(assimp REQUIRED)        # scenario meshes (STL/OBJ/PLY)
find_path(STB_INCLUDE_DIR stb_image_write.h PATH_SUFFIXES stb REQUIRED)  # PNG pictures (libstb-dev)
if(NOT BALLAST_FLIGHT_ONLY)
  # Capture files for the wire tools (src/wire, libpcap-dev); host only, the board never reads pcaps.
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(PCAP REQUIRED IMPORTED_TARGET libpcap)
endif()
if(BALLAST_BUILD_TESTS)
  find_package(GTest REQUIRED)
  find_package(benchmark REQUIRED)
endif()

# OctoMap's config exports plain variables; wrap them in an imported target.
if(NOT TARGET ballast_octomap)
  add_library(ballast_octomap INTERFACE)
  target_include_directories(ballast_octomap SYSTEM INTERFACE ${OCTOMAP_INCLUDE_DIRS})
  target_link_libraries(ballast_octomap INTERFACE ${OCTOMAP_LIBRARIES})
endif()

include(toolchain/cmake/ballast.cmake)

add_subdirectory(rt)
add_subdirectory(src/core)
add_subdirectory(drivers)
add_subdirectory(mission)
add_subdirectory(src)

if(BALLAST_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Install rules and the ballast-fc Debian package (CPack DEB; arm64 when cross-building).
include(toolchain/cmake/package.cmake)
