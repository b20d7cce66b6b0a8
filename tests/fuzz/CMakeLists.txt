# tests/fuzz — one libFuzzer target per parser (<name>_fuzz.cpp; see fuzz_target.hpp).
#   g++ build (always): fuzz-replay-<name> replays the seeds + deterministic mutations; ctest fuzz.<name>.
#   clang build (-DBALLAST_LIBFUZZER=ON, see toolchain/ballast fuzz): also fuzz-<name> with
#     -fsanitize=fuzzer (configure with -DBALLAST_SANITIZE=address,undefined,fuzzer-no-link so the
#     drivers library carries the coverage instrumentation).
option(BALLAST_LIBFUZZER "Build libFuzzer binaries (needs clang)" OFF)
# Sanitizer builds run unoptimised and instrumented: fewer mutations keep the smoke run within seconds.
if(BALLAST_SANITIZE OR CMAKE_BUILD_TYPE STREQUAL "Debug")
  set(default_iterations 300)
else()
  set(default_iterations 20000)
endif()
set(BALLAST_FUZZ_SMOKE_ITERATIONS ${default_iterations} CACHE STRING "Mutations per fuzz target in the ctest smoke run")

file(GLOB fuzz_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cpp")
set(fuzz_targets "")
foreach(source IN LISTS fuzz_sources)
  get_filename_component(stem "${source}" NAME_WE)
  string(REGEX REPLACE "_fuzz$" "" name "${stem}")
  string(REPLACE "_" "-" name "${name}")

  add_executable(fuzz-replay-${name} "${source}" "${CMAKE_CURRENT_SOURCE_DIR}/replay_main.cpp")
  target_include_directories(fuzz-replay-${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_link_libraries(fuzz-replay-${name} PRIVATE ballast::drivers ballast_warnings)
  set_target_properties(fuzz-replay-${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/tests/fuzz")
  add_test(NAME fuzz.${name} COMMAND fuzz-replay-${name} --iterations ${BALLAST_FUZZ_SMOKE_ITERATIONS})
  set_tests_properties(fuzz.${name} PROPERTIES LABELS "fuzz" TIMEOUT 120)
  list(APPEND fuzz_targets fuzz-replay-${name})

  if(BALLAST_LIBFUZZER)
    if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
      message(FATAL_ERROR "BALLAST_LIBFUZZER needs clang (CMAKE_CXX_COMPILER=clang++)")
    endif()
    add_executable(fuzz-${name} "${source}")
    target_include_directories(fuzz-${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
    target_link_libraries(fuzz-${name} PRIVATE ballast::drivers ballast_warnings)
    target_compile_options(fuzz-${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(fuzz-${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    set_target_properties(fuzz-${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/tests/fuzz")
    list(APPEND fuzz_targets fuzz-${name})
  endif()
endforeach()
add_custom_target(fuzz-all DEPENDS ${fuzz_targets})
