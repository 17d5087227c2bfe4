# The Debian package as built from this build tree (cpack -G DEB, no second build):
# package.build makes it, the others check it with dpkg-deb, lintian and
# systemd-analyze (docs/cli.md "Package"). Only meaningful with the /usr prefix that
# scripts/build and scripts/package configure; skipped (exit 77) otherwise.
set(pkg_dir ${CMAKE_BINARY_DIR}/package-test)
set(pkg_script ${CMAKE_CURRENT_SOURCE_DIR}/check_package.sh)
foreach(step build contents lintian units)
  add_test(NAME package.${step}
    COMMAND ${pkg_script} ${step} ${CMAKE_BINARY_DIR} ${pkg_dir} ${CMAKE_INSTALL_PREFIX})
  set_tests_properties(package.${step} PROPERTIES LABELS package SKIP_RETURN_CODE 77
    TIMEOUT 600)
  if(step STREQUAL "build")
    set_tests_properties(package.${step} PROPERTIES FIXTURES_SETUP geoposed_deb)
  else()
    set_tests_properties(package.${step} PROPERTIES FIXTURES_REQUIRED geoposed_deb)
  endif()
endforeach()
