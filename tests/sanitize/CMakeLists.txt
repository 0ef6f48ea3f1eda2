# Sanitizer exceptions for third-party code compiled into the tree (scripts/sanitize builds with
# -DHEADCAL_SANITIZE=ON). Each one names what it hides and why it is not ours to fix.
if(NOT HEADCAL_SANITIZE)
  return()
endif()
if(TARGET headcal_lcmtypes)
  # lcm-gen's C code: lcm_coretypes.h's __<type>_clone_array() calls memcpy(dst, src, 0) with
  # dst == NULL for an empty array (lcm_malloc(0) returns NULL). UB by the letter of the
  # nonnull attribute, harmless in glibc; UBSan (with -fno-sanitize-recover) would stop every
  # _copy() of a message with an empty array (test_lcmtypes). Only this check, only there.
  target_compile_options(headcal_lcmtypes PRIVATE -fno-sanitize=nonnull-attribute)
endif()
