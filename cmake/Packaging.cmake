# The Debian package: `scripts/package OUTDIR` (a fresh configure with
# -DCMAKE_INSTALL_PREFIX=/usr, build, `cpack -G DEB`), or `cpack -G DEB` in a build tree
# configured with that prefix (scripts/build does; the `package.*` tests check the result
# with dpkg-deb and lintian). What it holds:
#   /usr/bin/geoposed, /usr/bin/geoposectl         stripped (CPACK_STRIP_FILES)
#   /usr/lib/systemd/system/geoposed.{service,socket}, /usr/lib/sysusers.d/geoposed.conf,
#   /usr/lib/udev/rules.d/60-geoposed-iio.rules
#   /etc/geoposed/geoposed.yaml                    a conffile
#   /usr/share/man/man1/geoposed*.1.gz             generated from --help by help2man
#   /usr/share/doc/geoposed/                       copyright (machine-readable),
#       changelog.Debian.gz, README.md, service.md (the units' Documentation=), examples/
# Maintainer scripts (cmake/debian/): sysusers, units enabled/started/stopped/masked the
# way debhelper's dh_installsystemd does it.
set(GEOPOSED_DEB_RELEASE 1 CACHE STRING "Debian revision of the package (VERSION-RELEASE)")
set(GEOPOSED_DEB_VERSION "${PROJECT_VERSION}-${GEOPOSED_DEB_RELEASE}")
# The date of the changelog entry and of the man pages (reproducible builds: no clock).
set(GEOPOSED_RELEASE_DATE "Fri, 18 Dec 2026 00:00:00 +0000")
set(GEOPOSED_RELEASE_EPOCH 1797552000)

set(CPACK_PACKAGE_NAME geoposed)
set(CPACK_PACKAGE_VENDOR "geoposed")
set(CPACK_PACKAGE_CONTACT "geoposed maintainers <maintainers@users.noreply.geoposed.example>")
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "${CPACK_PACKAGE_CONTACT}")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
  "globally registered 6-DoF pose from camera, GNSS and IMU")
# One string (a CMake list would join lines with ';'); lines fit lintian's 80 columns.
string(CONCAT CPACK_PACKAGE_DESCRIPTION
  "geoposed gives a device with a GNSS receiver and an IMU (and later a\n"
  "camera) a globally registered 6-DoF pose (WGS84 / ENU), live. It reads\n"
  "NMEA over serial, PPS through libgpiod and IIO IMUs and magnetometers,\n"
  "fuses them in an error-state EKF and publishes the body and camera pose\n"
  "on a local socket, in its own protocol and in gpsd's. It also replays\n"
  "recorded or simulated sessions and measures its own accuracy against\n"
  "ground truth.\n"
  "\n"
  "This package holds the service (geoposed run, with systemd socket\n"
  "activation), its tools (geoposed replay, simulate, bench, session info,\n"
  "gnss decode) and the client geoposectl.")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_DEBIAN_PACKAGE_RELEASE ${GEOPOSED_DEB_RELEASE})
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGING_INSTALL_PREFIX ${CMAKE_INSTALL_PREFIX})
set(CPACK_STRIP_FILES TRUE)  # debug symbols stay in the build tree
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)  # dpkg-shlibdeps fills Depends
# postinst runs systemd-sysusers; deb-systemd-helper/-invoke are essential
# (init-system-helpers).
set(CPACK_DEBIAN_PACKAGE_DEPENDS "systemd")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
  ${CMAKE_CURRENT_LIST_DIR}/debian/postinst
  ${CMAKE_CURRENT_LIST_DIR}/debian/prerm
  ${CMAKE_CURRENT_LIST_DIR}/debian/postrm)
if(GEOPOSED_CONFIG_DIR STREQUAL "/etc/geoposed")  # conffiles must exist in the package
  list(APPEND CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${CMAKE_CURRENT_LIST_DIR}/debian/conffiles)
endif()
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION TRUE)

# Documentation: copyright, the Debian changelog (gzip -9n: no name, no time stamp),
# the pages the units and the README point at.
set(geoposed_doc_dir ${CMAKE_INSTALL_DATAROOTDIR}/doc/geoposed)
configure_file(${CMAKE_CURRENT_LIST_DIR}/debian/changelog.in
  ${CMAKE_BINARY_DIR}/debian/changelog.Debian @ONLY)
add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/debian/changelog.Debian.gz
  COMMAND gzip -9nf -k ${CMAKE_BINARY_DIR}/debian/changelog.Debian
  DEPENDS ${CMAKE_BINARY_DIR}/debian/changelog.Debian
  COMMENT "changelog.Debian.gz")
# Not uploaded to Debian: no bug to close (lintian's initial-upload-closes-no-bugs).
install(FILES ${CMAKE_CURRENT_LIST_DIR}/debian/lintian-overrides
        DESTINATION ${CMAKE_INSTALL_DATAROOTDIR}/lintian/overrides RENAME geoposed)
install(FILES ${CMAKE_CURRENT_LIST_DIR}/debian/copyright
              ${CMAKE_BINARY_DIR}/debian/changelog.Debian.gz
              ${PROJECT_SOURCE_DIR}/README.md ${PROJECT_SOURCE_DIR}/docs/service.md
        DESTINATION ${geoposed_doc_dir})
set(geoposed_package_files ${CMAKE_BINARY_DIR}/debian/changelog.Debian.gz)

# Man pages from --help (help2man), one for each program and each subcommand that does
# work. They are part of the normal build, so that cpack needs no second build.
find_program(GEOPOSED_HELP2MAN help2man)
if(GEOPOSED_HELP2MAN)
  set(geoposed_man_dir ${CMAKE_BINARY_DIR}/man)
  file(MAKE_DIRECTORY ${geoposed_man_dir})
  # geoposed_man_page(PAGE TARGET "ARGS --help" "NAME line")
  function(geoposed_man_page page target help name)
    add_custom_command(OUTPUT ${geoposed_man_dir}/${page}.1.gz
      COMMAND ${CMAKE_COMMAND} -E env SOURCE_DATE_EPOCH=${GEOPOSED_RELEASE_EPOCH}
              ${GEOPOSED_HELP2MAN} --no-info --section=1 --source=geoposed
              --manual=geoposed --name=${name} --help-option=${help}
              --version-string=${page}\ ${PROJECT_VERSION}
              --include=${CMAKE_CURRENT_LIST_DIR}/debian/man-common.h2m
              --output=${geoposed_man_dir}/${page}.1 $<TARGET_FILE:${target}>
      COMMAND gzip -9nf ${geoposed_man_dir}/${page}.1
      DEPENDS ${target} ${CMAKE_CURRENT_LIST_DIR}/debian/man-common.h2m
      COMMENT "man page ${page}(1)" VERBATIM)
    set_property(GLOBAL APPEND PROPERTY geoposed_man_pages ${geoposed_man_dir}/${page}.1.gz)
  endfunction()
  geoposed_man_page(geoposed geoposed "--help"
    "globally registered 6-DoF pose from camera, GNSS and IMU: service and tools")
  geoposed_man_page(geoposectl geoposectl "--help" "client of the geoposed pose service")
  geoposed_man_page(geoposed-run geoposed "run --help" "the live geoposed service")
  geoposed_man_page(geoposed-record geoposed "record --help"
    "record the live devices into a session")
  geoposed_man_page(geoposed-replay geoposed "replay --help"
    "run the geoposed pipeline on a recorded session")
  geoposed_man_page(geoposed-refine geoposed "refine --help"
    "offline bundle adjustment of a whole session: the bundle-adjusted reference")
  geoposed_man_page(geoposed-simulate geoposed "simulate --help"
    "write a synthetic session with ground truth")
  geoposed_man_page(geoposed-bench geoposed "bench --help"
    "accuracy of a replay against ground truth")
  geoposed_man_page(geoposed-session-info geoposed "session info --help"
    "describe a recorded session as JSON")
  geoposed_man_page(geoposed-gnss-decode geoposed "gnss decode --help"
    "decode NMEA 0183 into gpsd TPV JSON lines")
  geoposed_man_page(geoposed-magnetic geoposed "magnetic --help"
    "the World Magnetic Model at a point: declination, inclination, intensity")
  geoposed_man_page(geoposed-calibrate-camera geoposed "calibrate camera --help"
    "camera intrinsics from checkerboard images, written as a Kalibr camchain.yaml")
  geoposed_man_page(geoposed-export-colmap geoposed "export colmap --help"
    "a session as COLMAP inputs: images, cameras.txt, GNSS priors, run script")
  get_property(geoposed_man_pages GLOBAL PROPERTY geoposed_man_pages)
  install(FILES ${geoposed_man_pages} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
  list(APPEND geoposed_package_files ${geoposed_man_pages})
else()
  message(STATUS "help2man not found: no man pages (scripts/setup installs it)")
endif()
add_custom_target(package_files ALL DEPENDS ${geoposed_package_files})

include(CPack)
