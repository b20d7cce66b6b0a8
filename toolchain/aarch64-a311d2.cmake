# CMake toolchain for the Amlogic A311D2 flight computer (4x Cortex-A73 + 4x Cortex-A53, aarch64 Linux).
# Compiler: Debian's g++-aarch64-linux-gnu. Libraries: the sysroot built by toolchain/sysroot from
# Debian 12 arm64 packages (build/sysroot-aarch64). Host programs (idlc, cmake, git) come from the host.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)

set(BALLAST_SYSROOT "${CMAKE_CURRENT_LIST_DIR}/../build/sysroot-aarch64" CACHE PATH "aarch64 sysroot (toolchain/sysroot)")
get_filename_component(BALLAST_SYSROOT "${BALLAST_SYSROOT}" ABSOLUTE)
if(NOT EXISTS "${BALLAST_SYSROOT}/.ballast-sysroot")
  message(FATAL_ERROR "aarch64 sysroot missing at ${BALLAST_SYSROOT}: run toolchain/sysroot first "
                      "(or toolchain/ballast test-aarch64, which does it)")
endif()

set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_SYSROOT "${BALLAST_SYSROOT}")

# big.LITTLE tuning: code scheduled for the A73 that stays correct and fast on the A53.
set(CMAKE_C_FLAGS_INIT "-mcpu=cortex-a73.cortex-a53")
set(CMAKE_CXX_FLAGS_INIT "-mcpu=cortex-a73.cortex-a53")

# Search libraries, headers and CMake packages only in the sysroot; programs only on the host.
set(CMAKE_FIND_ROOT_PATH "${BALLAST_SYSROOT}")
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)

# Test binaries run under user-mode emulation; ctest and gtest_discover_tests use this launcher.
find_program(BALLAST_QEMU_AARCH64 qemu-aarch64-static)
if(BALLAST_QEMU_AARCH64)
  set(CMAKE_CROSSCOMPILING_EMULATOR "${BALLAST_QEMU_AARCH64};-L;${BALLAST_SYSROOT}")
endif()
