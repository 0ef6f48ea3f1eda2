# headcal's LCM message types: every lcmtypes/*.lcm holds one struct of package `headcal`,
# named like the file. lcm-gen runs at build time and emits
#   C       <build>/lcmtypes/include/lcmtypes/headcal_<type>.h and c/headcal_<type>.c, compiled
#           into the static library headcal_lcmtypes; include as <lcmtypes/headcal_<type>.h>
#           (LCM's own convention; the package prefix in the file name keeps it unique);
#   Java    headcal/<type>.java, compiled against Debian's lcm.jar into
#           <build>/lcmtypes/headcal-lcmtypes.jar (for lcm-spy: scripts/headcal-spy);
#   Python  <build>/lcmtypes/python/headcal/ (import headcal; for users' scripts).

find_program(LCM_GEN lcm-gen REQUIRED)

file(GLOB HEADCAL_LCM_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.lcm)
list(SORT HEADCAL_LCM_FILES)

set(gen ${CMAKE_CURRENT_BINARY_DIR})
set(HEADCAL_LCM_TYPES)
set(c_sources)
set(c_headers)
set(java_sources)
set(py_sources ${gen}/python/headcal/__init__.py)
foreach(lcm ${HEADCAL_LCM_FILES})
  get_filename_component(type ${lcm} NAME_WE)
  # The output lists below assume one struct per file, named like it, in package headcal.
  file(STRINGS ${lcm} decl REGEX "^[ \t]*(package|struct)[ \t]")
  if(NOT decl MATCHES "package[ \t]+headcal[^A-Za-z0-9_.]" OR NOT decl MATCHES "struct[ \t]+${type}([ \t]|$)")
    message(FATAL_ERROR "${lcm}: must declare 'package headcal;' and 'struct ${type}'")
  endif()
  list(LENGTH decl ndecl)
  if(NOT ndecl EQUAL 2)
    message(FATAL_ERROR "${lcm}: one package line and one struct per file")
  endif()
  list(APPEND HEADCAL_LCM_TYPES ${type})
  list(APPEND c_sources ${gen}/c/headcal_${type}.c)
  list(APPEND c_headers ${gen}/include/lcmtypes/headcal_${type}.h)
  list(APPEND java_sources ${gen}/java/headcal/${type}.java)
  list(APPEND py_sources ${gen}/python/headcal/${type}.py)
endforeach()
set(HEADCAL_LCM_TYPES ${HEADCAL_LCM_TYPES} PARENT_SCOPE)
set(HEADCAL_LCM_FILES ${HEADCAL_LCM_FILES} PARENT_SCOPE)

# lcm-gen rewrites python/headcal/__init__.py by appending: start from an empty tree.
add_custom_command(
  OUTPUT ${c_sources} ${c_headers} ${java_sources} ${py_sources}
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${gen}/c ${gen}/include ${gen}/java ${gen}/python
  COMMAND ${CMAKE_COMMAND} -E make_directory ${gen}/c ${gen}/include/lcmtypes ${gen}/java
          ${gen}/python
  COMMAND ${LCM_GEN} --c --c-cpath ${gen}/c --c-hpath ${gen}/include/lcmtypes
          --cinclude lcmtypes --java --jpath ${gen}/java --python --ppath ${gen}/python
          ${HEADCAL_LCM_FILES}
  DEPENDS ${HEADCAL_LCM_FILES} ${LCM_GEN}
  COMMENT "lcm-gen: C, Java and Python for ${HEADCAL_LCM_TYPES}"
  VERBATIM)

add_library(headcal_lcmtypes STATIC ${c_sources} ${c_headers})
target_include_directories(headcal_lcmtypes PUBLIC $<BUILD_INTERFACE:${gen}/include>
                                                   $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(headcal_lcmtypes PUBLIC PkgConfig::LCM)
set_target_properties(headcal_lcmtypes PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_custom_target(headcal_lcmtypes_python ALL DEPENDS ${py_sources})

# Java: a jar of the generated classes, with lcm.jar (same folder when installed) on its
# Class-Path as Debian's Java policy asks.
set(HEADCAL_LCM_JAR_CLASSPATH /usr/share/java/lcm.jar
    CACHE FILEPATH "lcm.jar the Java message types compile against")
find_package(Java COMPONENTS Development)
if(Java_JAVAC_EXECUTABLE AND Java_JAR_EXECUTABLE AND EXISTS ${HEADCAL_LCM_JAR_CLASSPATH})
  set(jar ${gen}/headcal-lcmtypes.jar)
  file(CONFIGURE OUTPUT ${gen}/manifest.txt CONTENT "Class-Path: lcm.jar\n")
  add_custom_command(
    OUTPUT ${jar}
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${gen}/classes
    COMMAND ${CMAKE_COMMAND} -E make_directory ${gen}/classes
    COMMAND ${Java_JAVAC_EXECUTABLE} -nowarn -encoding UTF-8 -classpath
            ${HEADCAL_LCM_JAR_CLASSPATH} -d ${gen}/classes ${java_sources}
    COMMAND ${Java_JAR_EXECUTABLE} cfm ${jar} ${gen}/manifest.txt -C ${gen}/classes .
    DEPENDS ${java_sources} ${gen}/manifest.txt
    COMMENT "javac + jar: headcal-lcmtypes.jar"
    VERBATIM)
  add_custom_target(headcal_lcmtypes_java ALL DEPENDS ${jar})
  set(HEADCAL_LCM_JAR ${jar} PARENT_SCOPE)

  # Installed as headcal-lcmtypes-VERSION.jar with the unversioned name as a symlink to it.
  set(jarname headcal-lcmtypes-${PROJECT_VERSION}.jar)
  file(MAKE_DIRECTORY ${gen}/install)
  file(CREATE_LINK ${jarname} ${gen}/install/headcal-lcmtypes.jar SYMBOLIC)
  install(FILES ${jar} DESTINATION ${CMAKE_INSTALL_DATADIR}/java RENAME ${jarname})
  install(FILES ${gen}/install/headcal-lcmtypes.jar DESTINATION ${CMAKE_INSTALL_DATADIR}/java)
else()
  message(STATUS "headcal: no javac/jar or ${HEADCAL_LCM_JAR_CLASSPATH}: no Java message types")
endif()

# Debian's path for Python 3 modules of any version (python3 -c 'import sys; print(sys.path)').
set(HEADCAL_PYTHON_DIR lib/python3/dist-packages
    CACHE STRING "Where the Python message types are installed, relative to the prefix")
install(DIRECTORY ${gen}/python/headcal DESTINATION ${HEADCAL_PYTHON_DIR}
        FILES_MATCHING PATTERN "*.py" PATTERN "__pycache__" EXCLUDE)
install(FILES ${c_headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/lcmtypes)
install(TARGETS headcal_lcmtypes ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES ${HEADCAL_LCM_FILES} DESTINATION ${CMAKE_INSTALL_DATADIR}/headcal/lcmtypes)
install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/headcal-spy DESTINATION ${CMAKE_INSTALL_BINDIR})
