# Included by the top-level CMakeLists.txt: the sumo-gui replay test (label gui). It runs a real
# sumo-gui under a virtual X server: needs xvfb-run (Debian: xvfb xauth) and a python3 (the PNG
# check uses the standard library only).
if(CAVG_BUILD_TESTS)
  # sumo-gui under a virtual X server: needs xvfb-run (Debian: xvfb xauth) and a python3.
  find_program(XVFB_RUN xvfb-run)
  find_program(CAVG_TEST_PYTHON NAMES python3)
  if(XVFB_RUN)
    add_test(NAME gui.replay_screenshot
             COMMAND bash ${PROJECT_SOURCE_DIR}/tests/gui/replay_screenshot.sh
                     $<TARGET_FILE:cavg> ${PROJECT_SOURCE_DIR} ${XVFB_RUN} ${CAVG_TEST_PYTHON})
    set_tests_properties(gui.replay_screenshot PROPERTIES LABELS gui TIMEOUT 900)
  else()
    message(STATUS "cavg: gui tests not registered (xvfb-run not found; Debian: xvfb xauth)")
  endif()
endif()
