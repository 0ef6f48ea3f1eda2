# The cell PC in a VM (ctest label cellvm, docs/cellvm.md): the Debian packages installed in a
# Debian 12 system booted with systemd as PID 1 (QEMU under TCG, the vcan VM's kernel), the
# service run there under the real systemd, and each behaviour the unit promises checked.
#
#   cellvm_debs     build the packages from this tree (tests/cellvm/build-debs)
#   cellvm_rootfs   build or reuse the cached root file system (tests/cellvm/build-rootfs)
#   cellvm_boot     one boot running every check in order (tests/cellvm/run, checks)
#   cellvm_<check>  that check's result, read from the boot's results folder
# Root is needed (mmdebstrap's root mode, apt in the VM is the VM's own): without it the
# fixtures fail and say so.
set(cellvm_dir ${CMAKE_CURRENT_SOURCE_DIR})
set(cellvm_out ${CMAKE_CURRENT_BINARY_DIR}/run)
set(cellvm_debs ${CMAKE_CURRENT_BINARY_DIR}/debs)

add_test(NAME cellvm_debs COMMAND ${cellvm_dir}/build-debs ${cellvm_debs})
set_tests_properties(cellvm_debs PROPERTIES LABELS cellvm FIXTURES_SETUP cellvm_debs TIMEOUT 900)
add_test(NAME cellvm_rootfs COMMAND ${cellvm_dir}/build-rootfs)
set_tests_properties(cellvm_rootfs PROPERTIES LABELS cellvm FIXTURES_SETUP cellvm_rootfs
                     TIMEOUT 900)
# what an operator holding a link key could send the controller (the key_private check): built
# here, run in the VM (the installed package's libraries are there)
add_executable(cellvm_forge forge.c)
target_link_libraries(cellvm_forge PRIVATE headcal_core)
add_test(NAME cellvm_boot COMMAND ${cellvm_dir}/run --timeout 1080 --debs ${cellvm_debs}
                                  --out ${cellvm_out} --forge $<TARGET_FILE:cellvm_forge>)
set_tests_properties(cellvm_boot PROPERTIES LABELS cellvm FIXTURES_SETUP cellvm_boot
                     FIXTURES_REQUIRED "cellvm_debs;cellvm_rootfs" TIMEOUT 1140)

# In the order tests/cellvm/checks runs them.
set(cellvm_checks setup service_up operator_calibrates outsider_refused key_private sandbox ip_allow
                  reload journal watchdog control_flood sigkill stop_mid upgrade remove_purge)
foreach(check ${cellvm_checks})
  add_test(NAME cellvm_${check} COMMAND ${cellvm_dir}/result ${cellvm_out} ${check})
  set_tests_properties(cellvm_${check} PROPERTIES LABELS cellvm FIXTURES_REQUIRED cellvm_boot
                       SKIP_RETURN_CODE 77 TIMEOUT 30)
endforeach()
