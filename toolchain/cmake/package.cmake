# Install rules and the Debian package of the flight program (issue 10).
#
#   cmake --install build/aarch64 --component flight --prefix /tmp/stage     # the files alone
#   toolchain/ballast package                                                # the arm64 .deb
#
# Package ballast-fc (component "flight"):
#   /usr/bin/ballast-fc                           the flight program
#   /etc/ballast/ballast-fc.yaml                  its configuration (a dpkg conffile: kept on upgrade)
#   /lib/systemd/system/ballast-fc.service        LimitRTPRIO, LimitMEMLOCK=infinity, CPUSchedulingPolicy, Nice,
#                                                 Restart=on-failure
#   /usr/share/doc/ballast-fc/deployment.md       the guide (docs/deployment.md)
#   /usr/share/doc/ballast-fc/kernel-cmdline.txt  isolcpus / nohz_full / rcu_nocbs / irqaffinity
#   /usr/share/doc/ballast-fc/kernel-settings.md  those, the performance governor, PREEMPT_RT
# Depends: for a cross build, the sysroot's shlibs files (toolchain/deploy/debian-depends reads the
# arm64 .debs the sysroot was unpacked from); for a native build, dpkg-shlibdeps.
set(BALLAST_DEPLOY_DIR "${PROJECT_SOURCE_DIR}/toolchain/deploy")

install(FILES "${BALLAST_DEPLOY_DIR}/ballast-fc.yaml" DESTINATION /etc/ballast COMPONENT flight)
install(FILES "${BALLAST_DEPLOY_DIR}/ballast-fc.service" DESTINATION /lib/systemd/system COMPONENT flight)
install(FILES "${PROJECT_SOURCE_DIR}/docs/deployment.md" "${BALLAST_DEPLOY_DIR}/kernel-cmdline.txt"
              "${BALLAST_DEPLOY_DIR}/kernel-settings.md"
        DESTINATION share/doc/ballast-fc COMPONENT flight)

set(CPACK_GENERATOR "DEB")
set(CPACK_PACKAGE_NAME "ballast-fc")
set(CPACK_PACKAGE_VERSION "${PROJECT_VERSION}")
set(CPACK_PACKAGE_VENDOR "Ballast")
set(CPACK_PACKAGE_CONTACT "Ballast flight software <flight-software@ballast.invalid>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Ballast flight program for ballast-tank exploration and inspection")
string(CONCAT CPACK_PACKAGE_DESCRIPTION
       "ballast-fc runs the LiDAR, IMU and autopilot drivers, the voxel mapping and the guidance of an aerial "
       "robot that explores and inspects ship ballast-water tanks, as real-time rate groups on the A311D2 "
       "flight computer. See /usr/share/doc/ballast-fc/deployment.md.")
set(CPACK_PACKAGING_INSTALL_PREFIX "/usr")
set(CPACK_DEBIAN_FILE_NAME "DEB-DEFAULT")  # ballast-fc_<version>_<arch>.deb
set(CPACK_DEBIAN_PACKAGE_SECTION "misc")
set(CPACK_DEBIAN_PACKAGE_PRIORITY "optional")
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL flight)
set(CPACK_COMPONENTS_GROUPING ALL_COMPONENTS_IN_ONE)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    "${BALLAST_DEPLOY_DIR}/debian/conffiles" "${BALLAST_DEPLOY_DIR}/debian/postinst"
    "${BALLAST_DEPLOY_DIR}/debian/prerm" "${BALLAST_DEPLOY_DIR}/debian/postrm")
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_STRIP_FILES ON)  # the board gets the stripped program; build/aarch64/bin keeps the debug one
set(CPACK_OUTPUT_FILE_PREFIX "${CMAKE_BINARY_DIR}/package")
if(CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR STREQUAL "aarch64")
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE "arm64")
  # Read when cpack runs (the binary exists then): Depends from the sysroot's shlibs.
  set(BALLAST_PACKAGE_BINARY "${CMAKE_BINARY_DIR}/bin/ballast-fc")
  set(BALLAST_PACKAGE_ARCHIVES "${CMAKE_SYSROOT}.apt/archives")
  find_program(BALLAST_PACKAGE_READELF NAMES aarch64-linux-gnu-readelf readelf)
  configure_file("${PROJECT_SOURCE_DIR}/toolchain/cmake/cpack_depends.cmake.in"
                 "${CMAKE_BINARY_DIR}/CPackDepends.cmake" @ONLY)
  set(CPACK_PROJECT_CONFIG_FILE "${CMAKE_BINARY_DIR}/CPackDepends.cmake")
else()
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
endif()
include(CPack)
