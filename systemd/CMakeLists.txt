# The service: systemd unit, its system user (sysusers.d), its state directory (tmpfiles.d) and
# the default configuration (a conffile in the Debian package).

set(HEADCAL_SYSTEMD_UNITDIR "" CACHE PATH "Where headcald.service is installed (default: systemd's)")
if(NOT HEADCAL_SYSTEMD_UNITDIR)
  # Debian 12's systemd.pc says /lib/systemd/system; it ignores the install prefix, so take
  # it only for the system prefix.
  pkg_get_variable(systemd_unitdir systemd systemdsystemunitdir)
  if(systemd_unitdir AND CMAKE_INSTALL_PREFIX STREQUAL "/usr")
    set(HEADCAL_SYSTEMD_UNITDIR ${systemd_unitdir})
  else()
    set(HEADCAL_SYSTEMD_UNITDIR ${CMAKE_INSTALL_PREFIX}/lib/systemd/system)
  endif()
endif()

install(FILES headcald.service DESTINATION ${HEADCAL_SYSTEMD_UNITDIR})
# the periodic check (headcal verify): shipped, not enabled
install(FILES headcal-verify.service headcal-verify.timer DESTINATION ${HEADCAL_SYSTEMD_UNITDIR})
install(FILES headcal.sysusers DESTINATION ${CMAKE_INSTALL_PREFIX}/lib/sysusers.d RENAME headcal.conf)
install(FILES headcal.tmpfiles DESTINATION ${CMAKE_INSTALL_PREFIX}/lib/tmpfiles.d RENAME headcal.conf)
install(FILES headcald.conf DESTINATION ${CMAKE_INSTALL_FULL_SYSCONFDIR}/headcal)
