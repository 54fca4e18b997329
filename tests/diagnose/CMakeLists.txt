# Discrepancy loop end to end on the real solver (docs/diagnose.md "Tests"): a base sweep (fixture), then one
# hidden-effect test and one null test, run side by side (one solver process each on a 2-core CI machine).
# The seed of the hidden test draws the hidden candidate and its strength; DD_DIAGNOSE_SEED overrides it.
set(DD_DIAGNOSE_SEED 2 CACHE STRING "seed of the hidden-effect test of the discrepancy loop")
set(DD_DIAGNOSE_NULL_SEED 1 CACHE STRING "seed of the null test of the discrepancy loop")
set(diag_work ${CMAKE_CURRENT_BINARY_DIR}/work)
set(diag_sh ${CMAKE_CURRENT_SOURCE_DIR}/diagnose_e2e.sh)
add_test(NAME diagnose_base_sweep COMMAND bash ${diag_sh} base ${PROJECT_BINARY_DIR} ${diag_work})
set_tests_properties(diagnose_base_sweep PROPERTIES FIXTURES_SETUP diag_base LABELS "e2e;diagnose" TIMEOUT 1500
                     ENVIRONMENT "PROCS=2;OMP_WAIT_POLICY=PASSIVE" RUN_SERIAL TRUE)
add_test(NAME diagnose_hidden_effect COMMAND bash ${diag_sh} hidden ${PROJECT_BINARY_DIR} ${diag_work} ${DD_DIAGNOSE_SEED})
add_test(NAME diagnose_null COMMAND bash ${diag_sh} null ${PROJECT_BINARY_DIR} ${diag_work} ${DD_DIAGNOSE_NULL_SEED})
set_tests_properties(diagnose_hidden_effect diagnose_null PROPERTIES FIXTURES_REQUIRED diag_base
                     LABELS "e2e;diagnose" TIMEOUT 2400 ENVIRONMENT "PROCS=1;OMP_WAIT_POLICY=PASSIVE")
