# ballast::rt — the executive. Depends on the standard library and Linux only.
ballast_component(ballast_rt DIR "${CMAKE_CURRENT_SOURCE_DIR}" ALIAS rt PUBLIC_DEPS Threads::Threads)
