# The hullcap program as a user runs it: the two README jobs' commands, the
# machine-readable last lines that external scripts parse, and bad input.
if(NOT TARGET hullcap)
  return()
endif()
foreach(_case help run_default studio_run_eval bad_input)
  add_test(NAME cli.${_case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh ${_case} $<TARGET_FILE:hullcap>
                   ${CMAKE_CURRENT_BINARY_DIR}/work_${_case})
  set_tests_properties(cli.${_case} PROPERTIES LABELS integration TIMEOUT 300)
endforeach()
