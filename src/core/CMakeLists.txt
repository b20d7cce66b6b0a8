# ballast::core — value types every layer shares: time, poses and frames, sensor messages.
# Depends on Eigen only; includes read "core/<file>.hpp".
ballast_component(ballast_core DIR "${CMAKE_CURRENT_SOURCE_DIR}" ALIAS core
                  INCLUDE_ROOT "${PROJECT_SOURCE_DIR}/src" PUBLIC_DEPS Eigen3::Eigen)
