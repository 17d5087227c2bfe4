# systemd units, sysusers entry and the example configuration (docs/service.md).
set(GEOPOSED_SYSTEMD_UNIT_DIR "lib/systemd/system" CACHE STRING
  "where unit files are installed, relative to the prefix (or absolute)")
install(FILES geoposed.service geoposed.socket DESTINATION ${GEOPOSED_SYSTEMD_UNIT_DIR})
install(FILES geoposed.sysusers DESTINATION lib/sysusers.d RENAME geoposed.conf)
# /etc/geoposed when configured with CMAKE_INSTALL_PREFIX=/usr (as for the .deb; the
# units name /usr/bin/geoposed and /etc/geoposed/geoposed.yaml). Follows the prefix
# unless given with -DGEOPOSED_CONFIG_DIR=DIR.
if(NOT DEFINED GEOPOSED_CONFIG_DIR)
  set(GEOPOSED_CONFIG_DIR "${CMAKE_INSTALL_FULL_SYSCONFDIR}/geoposed")
  set(GEOPOSED_CONFIG_DIR "${GEOPOSED_CONFIG_DIR}" PARENT_SCOPE)  # Packaging.cmake: conffiles
endif()
install(FILES geoposed.yaml DESTINATION ${GEOPOSED_CONFIG_DIR})
install(FILES geoposed.yaml DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples)
