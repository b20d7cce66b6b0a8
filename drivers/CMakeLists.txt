# ballast::drivers — wire protocols and device I/O. Depends on ballast::rt and ballast::core.
ballast_component(ballast_drivers DIR "${CMAKE_CURRENT_SOURCE_DIR}" ALIAS drivers
                  PUBLIC_DEPS ballast::rt ballast::core nlohmann_json::nlohmann_json)
