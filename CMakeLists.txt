cmake_minimum_required(VERSION 3.25)
project(headcal VERSION 0.1.0 LANGUAGES C CXX)

# Layout: include/headcal (public C API, hc_ prefix), src/*.c|*.cpp (the core library),
# src/<program>/ (each program's main), tests/test_*.c (one Check suite per module).
# New modules and suites are picked up by the globs below; a directory that needs its own
# rules (lcmtypes/, tests/<harness>/) brings a CMakeLists.txt and is added automatically.

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS ON) # _GNU_SOURCE-level APIs: clock_nanosleep, recvmsg cmsg, sched
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

option(HEADCAL_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(HEADCAL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HEADCAL_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(HEADCAL_TESTS "Build the test suites" ON)

include(GNUInstallDirs)
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(NLopt REQUIRED)
pkg_check_modules(INIH REQUIRED IMPORTED_TARGET inih)
pkg_check_modules(JSONC REQUIRED IMPORTED_TARGET json-c)
pkg_check_modules(MODBUS REQUIRED IMPORTED_TARGET libmodbus)
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)

add_compile_options(-Wall -Wextra)
if(HEADCAL_WERROR)
  add_compile_options(-Werror)
endif()
if(HEADCAL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

add_compile_definitions(HEADCAL_VERSION="${PROJECT_VERSION}"
                        HEADCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                        HEADCAL_DATADIR="${CMAKE_INSTALL_FULL_DATADIR}/headcal"
                        HEADCAL_SYSCONFDIR="${CMAKE_INSTALL_FULL_SYSCONFDIR}/headcal")

# Message types (lcm-gen) come first: the core library compiles their C code.
if(EXISTS ${PROJECT_SOURCE_DIR}/lcmtypes/CMakeLists.txt)
  add_subdirectory(lcmtypes)
endif()

file(GLOB HEADCAL_CORE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*.c
     ${PROJECT_SOURCE_DIR}/src/*.cpp)
add_library(headcal_core STATIC ${HEADCAL_CORE_SOURCES})
target_include_directories(headcal_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
                                               $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(headcal_core PUBLIC Eigen3::Eigen NLopt::nlopt PkgConfig::INIH
                      PkgConfig::JSONC PkgConfig::MODBUS PkgConfig::LCM PkgConfig::SYSTEMD
                      PkgConfig::PLPLOT Threads::Threads m)
set_target_properties(headcal_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
if(TARGET headcal_lcmtypes)
  target_link_libraries(headcal_core PUBLIC headcal_lcmtypes)
endif()

# Programs: every folder under src/ with a main.c is one program named after the folder.
file(GLOB HEADCAL_PROGRAM_MAINS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*/main.c)
foreach(main ${HEADCAL_PROGRAM_MAINS})
  get_filename_component(dir ${main} DIRECTORY)
  get_filename_component(prog ${dir} NAME)
  file(GLOB prog_sources CONFIGURE_DEPENDS ${dir}/*.c)
  add_executable(${prog} ${prog_sources})
  target_link_libraries(${prog} PRIVATE headcal_core)
  if(prog STREQUAL "headcald")
    install(TARGETS ${prog} DESTINATION ${CMAKE_INSTALL_SBINDIR}) # a daemon: sbin only
  else()
    install(TARGETS ${prog} DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endforeach()

install(DIRECTORY examples/ DESTINATION ${CMAKE_INSTALL_DATADIR}/headcal/examples)

# Man pages, the systemd unit and other installed data bring their own rules.
foreach(dir docs/man systemd pkgconfig)
  if(EXISTS ${PROJECT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

if(HEADCAL_TESTS)
  enable_testing()
  pkg_check_modules(CHECK REQUIRED IMPORTED_TARGET check)
  file(GLOB HEADCAL_UNIT_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/test_*.c)
  foreach(src ${HEADCAL_UNIT_TESTS})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE headcal_core PkgConfig::CHECK)
    add_test(NAME ${name} COMMAND ${name})
    # CK_VERBOSITY=normal prints Check's summary line; CK_FORK=yes isolates crashes.
    set_tests_properties(${name} PROPERTIES LABELS "unit" ENVIRONMENT
                         "CK_VERBOSITY=normal;CK_FORK=yes;HEADCAL_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  endforeach()
  # Unit suites that inject faults also run with `ctest -L faults` (docs/reliability.md).
  foreach(t test_config_corpus test_lcm_check test_store test_cycle test_canopen)
    if(TEST ${t})
      set_property(TEST ${t} APPEND PROPERTY LABELS faults)
    endif()
  endforeach()
  file(GLOB HEADCAL_TEST_HARNESSES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/*/CMakeLists.txt)
  foreach(cm ${HEADCAL_TEST_HARNESSES})
    get_filename_component(dir ${cm} DIRECTORY)
    add_subdirectory(${dir})
  endforeach()
endif()

file(GLOB HEADCAL_BENCH CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/bench_*.c)
foreach(src ${HEADCAL_BENCH})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE headcal_core)
endforeach()
