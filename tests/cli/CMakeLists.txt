# The exit-code table of docs/errors.md, one test per tool (exit_codes_<tool>): each case provokes one code with a
# real input. The calib tools' runs use the fake solver of tests/calib.
set(exit_codes_work ${CMAKE_CURRENT_BINARY_DIR}/work)
foreach(tool dem-run dem-import-liggghts dem-angles dem-sweep dem-iso dem-diagnose dem-calibrate)
  add_test(NAME exit_codes_${tool}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/exit_codes.sh ${tool} ${PROJECT_BINARY_DIR} ${exit_codes_work}
                   $<TARGET_FILE:fake-dem-run>)
  set_tests_properties(exit_codes_${tool} PROPERTIES LABELS "cli" TIMEOUT 120)
endforeach()
