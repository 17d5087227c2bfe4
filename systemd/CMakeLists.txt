# systemd units, sysusers entry, the udev rule for IIO devices and the example
# configuration (docs/service.md).
set(GEOPOSED_SYSTEMD_UNIT_DIR "lib/systemd/system" CACHE STRING
  "where unit files are installed, relative to the prefix (or absolute)")
set(GEOPOSED_UDEV_RULES_DIR "lib/udev/rules.d" CACHE STRING
  "where the udev rule is installed, relative to the prefix (or absolute)")
# /etc/geoposed when configured with CMAKE_INSTALL_PREFIX=/usr (as for the .deb).
# Follows the prefix unless given with -DGEOPOSED_CONFIG_DIR=DIR.
if(NOT DEFINED GEOPOSED_CONFIG_DIR)
  set(GEOPOSED_CONFIG_DIR "${CMAKE_INSTALL_FULL_SYSCONFDIR}/geoposed")
  set(GEOPOSED_CONFIG_DIR "${GEOPOSED_CONFIG_DIR}" PARENT_SCOPE)  # Packaging.cmake: conffiles
endif()
# The units name the installed executable, configuration and documentation, so they
# follow the prefix (/usr/bin/geoposed and /etc/geoposed/geoposed.yaml for the .deb).
foreach(unit geoposed.service geoposed.socket)
  configure_file(${unit}.in ${CMAKE_CURRENT_BINARY_DIR}/${unit} @ONLY)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/${unit} DESTINATION ${GEOPOSED_SYSTEMD_UNIT_DIR})
endforeach()
install(FILES geoposed.sysusers DESTINATION lib/sysusers.d RENAME geoposed.conf)
# Prepares the IIO buffers that the service cannot set up under ProtectKernelTunables=.
install(FILES 60-geoposed-iio.rules DESTINATION ${GEOPOSED_UDEV_RULES_DIR})
install(FILES geoposed.yaml DESTINATION ${GEOPOSED_CONFIG_DIR})
install(FILES geoposed.yaml DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples)
