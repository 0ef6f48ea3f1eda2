# Man pages: docs/man/NAME.SECTION.scd -> NAME.SECTION with scdoc at build time.
find_program(SCDOC scdoc)
if(NOT SCDOC)
  message(STATUS "headcal: scdoc not found, no man pages")
  return()
endif()

file(GLOB HEADCAL_MAN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.scd)
set(pages)
foreach(src ${HEADCAL_MAN_SOURCES})
  get_filename_component(page ${src} NAME)
  string(REGEX REPLACE "\\.scd$" "" page ${page})
  string(REGEX REPLACE "^.*\\.([1-9])$" "\\1" section ${page})
  set(out ${CMAKE_CURRENT_BINARY_DIR}/${page})
  add_custom_command(OUTPUT ${out}
                     COMMAND ${SCDOC} < ${src} > ${out}
                     DEPENDS ${src}
                     COMMENT "scdoc: ${page}")
  list(APPEND pages ${out})
  install(FILES ${out} DESTINATION ${CMAKE_INSTALL_MANDIR}/man${section})
endforeach()
add_custom_target(headcal_man ALL DEPENDS ${pages})
