# src/ — programs and glue: configuration, telemetry, simulator, ground station, tools.
# ballast::app collects every .cpp under src/ except core/ (its own library) and programs/
# (one executable per file). Includes read "config/<file>.hpp", "sim/<file>.hpp", ...
set(app_exclude "/src/(core|programs)/")
if(BALLAST_FLIGHT_ONLY)
  set(app_exclude "/src/(core|programs|${BALLAST_HOST_ONLY_AREAS})/")
endif()
ballast_component(ballast_app DIR "${CMAKE_CURRENT_SOURCE_DIR}" ALIAS app
                  EXCLUDE "${app_exclude}"
                  INCLUDE_ROOT "${PROJECT_SOURCE_DIR}/src"
                  PUBLIC_DEPS ballast::rt ballast::core ballast::drivers ballast::mission
                              yaml-cpp nlohmann_json::nlohmann_json embree assimp::assimp CycloneDDS::ddsc)
target_include_directories(ballast_app SYSTEM PUBLIC "${STB_INCLUDE_DIR}")
if(NOT BALLAST_FLIGHT_ONLY)
  target_link_libraries(ballast_app PUBLIC PkgConfig::PCAP)  # src/wire: capture files
endif()

# Each programs/<name>.cpp is the program build/bin/<name>.
file(GLOB program_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/programs/*.cpp")
set(BALLAST_FLIGHT_PROGRAMS "ballast-fc" CACHE STRING "programs built in flight-only builds")
foreach(source IN LISTS program_sources)
  get_filename_component(name "${source}" NAME_WE)
  if(BALLAST_FLIGHT_ONLY AND NOT name IN_LIST BALLAST_FLIGHT_PROGRAMS)
    continue()
  endif()
  ballast_program(${name} SOURCES "${source}" DEPS ballast::app)
endforeach()
