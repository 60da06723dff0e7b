# The ABI check of libsvdag (svdag.h, "ABI"): the public types and functions
# of the debug-info build of the library (svdag_abi_probe, libsvdag/abi)
# against the baseline recorded in libsvdag/abi/.
if(NOT TARGET svdag_abi_probe)
  return()
endif()
add_test(NAME abi.matches_the_recorded_baseline
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_abi.sh $<TARGET_FILE:svdag_abi_probe>
          ${PROJECT_SOURCE_DIR}/libsvdag/include ${PROJECT_SOURCE_DIR}/libsvdag/abi/svdag.abi
          ${PROJECT_SOURCE_DIR}/libsvdag/abi/suppressions.ini)
