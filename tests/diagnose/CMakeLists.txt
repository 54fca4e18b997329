# Discrepancy loop end to end on the real solver (docs/diagnose.md "Tests"): a base sweep (fixture), then hidden-effect
# tests on several seeds with a required pass count, a null test and an out-of-family test, two at a time (one
# solver process each on a 2-core CI machine), with the cheaper CI diagnosis file data/diagnose/diagnose_ci.toml.
# The seeds and the pass count were fixed before any of these draws was run: the hidden seeds are the three after
# the fresh seeds 31-60 of the shipped file's identification rate. A hidden test fails on a wrong cause; a miss
# ("none") only counts against the pass count.
set(DD_DIAGNOSE_HIDDEN_SEEDS 61 62 63 CACHE STRING "seeds of the hidden-effect tests of the discrepancy loop")
set(DD_DIAGNOSE_MIN_NAMED 1 CACHE STRING "how many of the hidden-effect tests must name their effect")
set(DD_DIAGNOSE_NULL_SEED 61 CACHE STRING "seed of the null test of the discrepancy loop")
set(DD_DIAGNOSE_OOF_SEED 61 CACHE STRING "seed of the out-of-family test of the discrepancy loop")
set(DD_DIAGNOSE_OOF_NAME wall_friction CACHE STRING "the [[out_of_family]] effect of the out-of-family test")
set(diag_work ${CMAKE_CURRENT_BINARY_DIR}/work)
set(diag_sh ${CMAKE_CURRENT_SOURCE_DIR}/diagnose_e2e.sh)
set(diag_env "PROCS=1;OMP_WAIT_POLICY=PASSIVE")
add_test(NAME diagnose_base_sweep COMMAND bash ${diag_sh} base ${PROJECT_BINARY_DIR} ${diag_work})
set_tests_properties(diagnose_base_sweep PROPERTIES FIXTURES_SETUP diag_base LABELS "e2e;diagnose" TIMEOUT 1500
                     ENVIRONMENT "PROCS=2;OMP_WAIT_POLICY=PASSIVE" RUN_SERIAL TRUE)
set(diag_hidden_tests)
foreach(seed ${DD_DIAGNOSE_HIDDEN_SEEDS})
  add_test(NAME diagnose_hidden_${seed} COMMAND bash ${diag_sh} hidden ${PROJECT_BINARY_DIR} ${diag_work} ${seed})
  list(APPEND diag_hidden_tests diagnose_hidden_${seed})
endforeach()
add_test(NAME diagnose_null COMMAND bash ${diag_sh} null ${PROJECT_BINARY_DIR} ${diag_work} ${DD_DIAGNOSE_NULL_SEED})
add_test(NAME diagnose_out_of_family COMMAND bash ${diag_sh} oof ${PROJECT_BINARY_DIR} ${diag_work}
         ${DD_DIAGNOSE_OOF_SEED} ${DD_DIAGNOSE_OOF_NAME})
set_tests_properties(${diag_hidden_tests} diagnose_null diagnose_out_of_family PROPERTIES
                     FIXTURES_REQUIRED diag_base LABELS "e2e;diagnose" TIMEOUT 2400 ENVIRONMENT "${diag_env}")
add_test(NAME diagnose_hidden_pass_count COMMAND bash ${diag_sh} count ${PROJECT_BINARY_DIR} ${diag_work}
         ${DD_DIAGNOSE_MIN_NAMED} ${DD_DIAGNOSE_HIDDEN_SEEDS})
set_tests_properties(diagnose_hidden_pass_count PROPERTIES DEPENDS "${diag_hidden_tests}" LABELS "e2e;diagnose")
