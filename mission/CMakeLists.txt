# ballast::mission — the autonomy as pure computation (no threads, sockets or files).
# Depends on ballast::core, Eigen and OctoMap (interchange) only.
ballast_component(ballast_mission DIR "${CMAKE_CURRENT_SOURCE_DIR}" ALIAS mission
                  PUBLIC_DEPS ballast::core Eigen3::Eigen ballast_octomap)
