# tests/ — unit and integration tests (GoogleTest), benchmarks, fuzz targets, layering check.
include(GoogleTest)

# tests/support: helpers shared by test binaries (allocation counter, temp dirs, data paths).
file(GLOB support_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp")
add_library(ballast_test_support STATIC ${support_sources})
target_include_directories(ballast_test_support PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(ballast_test_support PUBLIC ballast::app GTest::gtest PRIVATE ballast_warnings)
target_compile_definitions(ballast_test_support PUBLIC
  BALLAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  BALLAST_SHARED_DATA_DIR="${BALLAST_SHARED_DATA}"
  BALLAST_BINARY_DIR="${CMAKE_BINARY_DIR}")

# One GoogleTest binary per folder of tests/unit (and tests/integration): ballast-test-<area>.
# A new test file needs no CMake edit; a new area is a new folder.
function(ballast_test_area kind dir)
  get_filename_component(area "${dir}" NAME)
  if(BALLAST_FLIGHT_ONLY AND (kind STREQUAL "integration" OR area MATCHES "^(${BALLAST_HOST_ONLY_AREAS})$"))
    return()
  endif()
  file(GLOB sources CONFIGURE_DEPENDS "${dir}/*.cpp")
  if(NOT sources)
    return()
  endif()
  set(target ballast-${kind}-${area})
  add_executable(${target} ${sources})
  target_link_libraries(${target} PRIVATE ballast_test_support GTest::gtest_main GTest::gmock ballast_warnings)
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/tests")
  gtest_discover_tests(${target} DISCOVERY_MODE PRE_TEST TEST_PREFIX "${area}." DISCOVERY_TIMEOUT 60
                       TEST_LIST ${target}_TESTS PROPERTIES TIMEOUT 600)
  # Labels "<kind>" and "<area>" (the tsan preset selects label rt). gtest_discover_tests re-splits list
  # values (LABELS "a;b" arrives as LABELS a b, which sets LABELS=a only), so a script that ctest includes
  # after the discovered tests exist sets the list instead.
  set(labels_script "${CMAKE_CURRENT_BINARY_DIR}/${target}_labels.cmake")
  file(WRITE "${labels_script}"
       "foreach(test IN LISTS ${target}_TESTS)\n  set_tests_properties(\"\${test}\" PROPERTIES LABELS \"${kind};${area}\")\nendforeach()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${labels_script}")
endfunction()

foreach(kind IN ITEMS unit integration)
  file(GLOB areas LIST_DIRECTORIES true "${CMAKE_CURRENT_SOURCE_DIR}/${kind}/*")
  foreach(dir IN LISTS areas)
    if(IS_DIRECTORY "${dir}")
      ballast_test_area(${kind} "${dir}")
    endif()
  endforeach()
endforeach()

# The fc integration tests start the flight program itself (build/bin/ballast-fc).
if(TARGET ballast-integration-fc AND TARGET ballast-fc)
  add_dependencies(ballast-integration-fc ballast-fc)
endif()

# ballast-bench: one program, one suite per file in tests/bench (registered with BALLAST_BENCH_SUITE).
file(GLOB bench_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp")
if(BALLAST_FLIGHT_ONLY)
  # On the board: the suites that measure flight code alone (the others drive the simulator).
  list(FILTER bench_sources INCLUDE REGEX "/bench/(bench_main|rt|map|tsp)\\.cpp$")
endif()
ballast_program(ballast-bench SOURCES ${bench_sources} DEPS ballast_test_support benchmark::benchmark)
target_include_directories(ballast-bench PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
# The map suite's ESDF baseline (DESIGN §7): dynamicEDT3D, found in the top-level CMakeLists.
target_include_directories(ballast-bench SYSTEM PRIVATE ${DYNAMICEDT3D_INCLUDE_DIRS})
target_link_libraries(ballast-bench PRIVATE ${DYNAMICEDT3D_LIBRARIES})
add_test(NAME bench.lists_suites COMMAND ballast-bench --list)

# Every program answers --help (exit 0) and refuses an unknown option (non-zero, one line).
add_test(NAME programs.answer_help
         COMMAND ${CMAKE_COMMAND} -DBIN_DIR=${CMAKE_BINARY_DIR}/bin
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_programs.cmake)

# The dependency direction of DESIGN §2, checked on the #include lines of every source file.
add_test(NAME layering.include_rule
         COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/layering_check.cmake)

# The code is formatted (.clang-format at the root). Fix with: toolchain/ballast format
find_program(CLANG_FORMAT clang-format)
if(CLANG_FORMAT)
  add_test(NAME format.clang_format
           COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -DCLANG_FORMAT=${CLANG_FORMAT}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/format_check.cmake)
endif()

# A cross build is what it claims: AArch64 ELF only, shared libraries only from the sysroot.
if(CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR STREQUAL "aarch64")
  find_program(BALLAST_READELF NAMES aarch64-linux-gnu-readelf readelf REQUIRED)
  add_test(NAME cross.elf_is_aarch64
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DSYSROOT=${CMAKE_SYSROOT}
                   -DREADELF=${BALLAST_READELF} -P ${CMAKE_CURRENT_SOURCE_DIR}/elf_check.cmake)
  set_tests_properties(cross.elf_is_aarch64 PROPERTIES LABELS "unit;cross")
endif()

# The ballast-fc Debian package builds and holds what docs/deployment.md lists (arm64 when cross-built).
find_program(BALLAST_DPKG_DEB dpkg-deb)
if(BALLAST_DPKG_DEB AND TARGET ballast-fc)
  if(CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR STREQUAL "aarch64")
    set(package_arch arm64)
    set(package_machine AArch64)
  else()
    execute_process(COMMAND dpkg --print-architecture OUTPUT_VARIABLE package_arch OUTPUT_STRIP_TRAILING_WHITESPACE)
    set(package_machine "X86-64")
  endif()
  find_program(BALLAST_PACKAGE_READELF_TEST NAMES aarch64-linux-gnu-readelf readelf)
  add_test(NAME package.ballast_fc_deb
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DARCH=${package_arch}
                   -DMACHINE=${package_machine} -DREADELF=${BALLAST_PACKAGE_READELF_TEST}
                   -DOUT=${CMAKE_BINARY_DIR}/package-check -P ${CMAKE_CURRENT_SOURCE_DIR}/package_check.cmake)
  set_tests_properties(package.ballast_fc_deb PROPERTIES LABELS "unit;package" TIMEOUT 600)
endif()

# Fuzz targets for every parser: libFuzzer binaries in a clang build, replay smoke runs (fuzz.<name>) here.
# (Host only: they fuzz the parsers' logic, which the cross build shares.)
if(NOT BALLAST_FLIGHT_ONLY)
  add_subdirectory(fuzz)
endif()
