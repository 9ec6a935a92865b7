# Included by the top-level CMakeLists.txt: the probe of issue 27 (label probe). It replays every
# case of the probe's list against the built binary: the exit code, the first line of stderr, and
# that the run directory a refused command was pointed at is byte-identical afterwards.
if(CAVG_BUILD_TESTS)
  add_test(NAME probe.cases
           COMMAND bash ${PROJECT_SOURCE_DIR}/tests/probe/probe.sh $<TARGET_FILE:cavg>
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(probe.cases PROPERTIES LABELS probe TIMEOUT 600)
endif()
