cmake_minimum_required(VERSION 3.25)
project(headcal VERSION 0.1.0 LANGUAGES C CXX)

# The architecture, as the build states it (README.md "Layout"):
#   lcmtypes/      the LCM message types (lcm-gen: C library, Java jar, Python package)
#   src/           headcal_core, the core library: kinematics, planner, evaluation, config,
#                  field I/O (CAN, CANopen, Modbus), the cycle state machine, store, LCM
#                  publishing. Flat, with prefixes (can_*, plan_*, kin_*). It depends on no
#                  deliverable below.
#   src/headcald/  the daemon: its runner (poll loop, actions, LCM translation) and main
#   src/cli/       headcal, the command-line front end (headcal_cli: the subcommands)
#   src/sim/       headcal_sim: the simulated cell (robot, CANopen nodes, gauge servers,
#                  controller) and the session harness the demo and the e2e tests use
#   include/headcal/  the public headers that libheadcal-dev installs (an explicit list)
#   tests/, bench/    one Check suite per module, harnesses, benchmarks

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
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)

add_compile_options(-Wall -Wextra)
if(HEADCAL_WERROR)
  add_compile_options(-Werror)
endif()
if(HEADCAL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

add_compile_definitions(HEADCAL_VERSION="${PROJECT_VERSION}"
                        HEADCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The installed paths, for the public headers too (include/headcal/hc_paths.h.in).
set(HEADCAL_SYSCONFDIR ${CMAKE_INSTALL_FULL_SYSCONFDIR}/headcal)
set(HEADCAL_DATADIR ${CMAKE_INSTALL_FULL_DATADIR}/headcal)
# The results' default home is /var/lib/headcal whatever the prefix: the unit's StateDirectory=.
set(HEADCAL_STATEDIR /var/lib/headcal CACHE PATH "Default [daemon] state_dir")
configure_file(include/headcal/hc_paths.h.in ${PROJECT_BINARY_DIR}/include/headcal/hc_paths.h
               @ONLY)

# Message types (lcm-gen) come first: the core library compiles their C code.
add_subdirectory(lcmtypes)

add_subdirectory(src)          # headcal_core
add_subdirectory(src/sim)      # headcal_sim
add_subdirectory(src/cli)      # headcal_cli, headcal
add_subdirectory(src/headcald) # headcald

install(DIRECTORY examples/ DESTINATION ${CMAKE_INSTALL_DATADIR}/headcal/examples)

add_subdirectory(docs/man) # scdoc: headcal(1), headcald(8), headcald.conf(5), headcal-spy(1)
add_subdirectory(systemd)  # the unit, sysusers and tmpfiles
add_subdirectory(pkgconfig) # libheadcal-dev: the public headers, the core library, headcal.pc

if(HEADCAL_TESTS)
  enable_testing()
  pkg_check_modules(CHECK REQUIRED IMPORTED_TARGET check)
  add_subdirectory(tests)
endif()

add_subdirectory(bench)
