# Included by the top-level CMakeLists.txt: the main job's pictures (tools/run_main.sh with setup
# skipped, tools/plot_main.py; needs python3-matplotlib), label plots.
if(CAVG_BUILD_TESTS)
  add_test(NAME plots.main_job COMMAND bash ${PROJECT_SOURCE_DIR}/tests/plots/main_job_pictures.sh
           $<TARGET_FILE:cavg> ${PROJECT_SOURCE_DIR})
  add_test(NAME plots.plot_main_selftest COMMAND ${PROJECT_SOURCE_DIR}/tools/plot_main.py --selftest)
  set_tests_properties(plots.main_job plots.plot_main_selftest PROPERTIES LABELS plots TIMEOUT 600)
endif()
