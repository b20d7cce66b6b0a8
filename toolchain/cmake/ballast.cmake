# Helpers shared by the component CMakeLists files.

# ballast_component(<target> DIR <dir> [EXCLUDE <regex>] [PUBLIC_DEPS ...] [INCLUDE_ROOT <dir>])
# Builds one library from every .cpp under DIR (recursively, re-globbed at build time so a new
# file needs no CMake edit). A component without sources yet is an INTERFACE library, so the
# dependency graph exists from the first commit. Targets are aliased as ballast::<name>.
function(ballast_component target)
  cmake_parse_arguments(ARG "" "DIR;EXCLUDE;ALIAS;INCLUDE_ROOT" "PUBLIC_DEPS" ${ARGN})
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS "${ARG_DIR}/*.cpp")
  if(ARG_EXCLUDE)
    list(FILTER sources EXCLUDE REGEX "${ARG_EXCLUDE}")
  endif()
  if(NOT ARG_INCLUDE_ROOT)
    set(ARG_INCLUDE_ROOT "${PROJECT_SOURCE_DIR}")
  endif()
  if(sources)
    add_library(${target} STATIC ${sources})
    target_include_directories(${target} PUBLIC "${ARG_INCLUDE_ROOT}")
    target_link_libraries(${target} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ballast_warnings)
    set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  else()
    add_library(${target} INTERFACE)
    target_include_directories(${target} INTERFACE "${ARG_INCLUDE_ROOT}")
    target_link_libraries(${target} INTERFACE ${ARG_PUBLIC_DEPS})
  endif()
  add_library(ballast::${ARG_ALIAS} ALIAS ${target})
endfunction()

# ballast_program(<name> SOURCES ... [DEPS ...]): an executable in build/bin.
# The programs in BALLAST_FLIGHT_PROGRAMS install as component "flight" (the ballast-fc Debian package,
# toolchain/cmake/package.cmake) and link with --as-needed, so they record only the shared libraries
# they use (ballast::app also carries the simulator's libraries, which the board need not have);
# every other program installs as component "tools".
function(ballast_program name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} ballast_warnings)
  if(name IN_LIST BALLAST_FLIGHT_PROGRAMS)
    target_link_options(${name} PRIVATE -Wl,--as-needed)
    install(TARGETS ${name} RUNTIME DESTINATION bin COMPONENT flight)
  else()
    install(TARGETS ${name} RUNTIME DESTINATION bin COMPONENT tools)
  endif()
endfunction()
