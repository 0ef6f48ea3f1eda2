# For integrators (libheadcal-dev): the public headers, the static core library with the
# message types it links, and headcal.pc. Both libraries are static only, so headcal.pc lists
# their dependencies under Requires: plain `pkg-config --cflags --libs headcal` links.
configure_file(headcal.pc.in ${CMAKE_CURRENT_BINARY_DIR}/headcal.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/headcal.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
install(TARGETS headcal_core ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/headcal DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.h" PATTERN "*_private.h" EXCLUDE)
