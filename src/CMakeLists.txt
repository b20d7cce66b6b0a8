# src/ — programs and glue: configuration, telemetry, simulator, ground station, tools.
# ballast::app collects every .cpp under src/ except core/ (its own library) and programs/
# (one executable per file). Includes read "config/<file>.hpp", "sim/<file>.hpp", ...
ballast_component(ballast_app DIR "${CMAKE_CURRENT_SOURCE_DIR}" ALIAS app
                  EXCLUDE "/src/(core|programs)/"
                  INCLUDE_ROOT "${PROJECT_SOURCE_DIR}/src"
                  PUBLIC_DEPS ballast::rt ballast::core ballast::drivers ballast::mission
                              yaml-cpp nlohmann_json::nlohmann_json embree assimp::assimp CycloneDDS::ddsc)
target_include_directories(ballast_app SYSTEM PUBLIC "${STB_INCLUDE_DIR}")

# Each programs/<name>.cpp is the program build/bin/<name>.
file(GLOB program_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/programs/*.cpp")
foreach(source IN LISTS program_sources)
  get_filename_component(name "${source}" NAME_WE)
  ballast_program(${name} SOURCES "${source}" DEPS ballast::app)
endforeach()
