# Included by the top-level CMakeLists.txt: the SLURM sweep test (label slurm). It submits a tiny
# suite to a real SLURM (tools/slurm_local.sh starts a one-node cluster on localhost; tools/test.sh
# does so before ctest). Without a reachable SLURM the test reports itself skipped, unless
# CAVG_REQUIRE_SLURM=1 (tools/test.sh sets it), when that is a failure.
if(CAVG_BUILD_TESTS)
  add_test(NAME slurm.sweep_array_resume
           COMMAND bash ${PROJECT_SOURCE_DIR}/tests/slurm/sweep_array_resume.sh
                   $<TARGET_FILE:cavg> ${PROJECT_SOURCE_DIR})
  set_tests_properties(slurm.sweep_array_resume PROPERTIES LABELS slurm TIMEOUT 900
                       SKIP_RETURN_CODE 77)
endif()
