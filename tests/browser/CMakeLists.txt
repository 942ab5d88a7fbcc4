# browser_view: GET /simulations/{id}/view in headless chromium against the real server
# (tests/browser/view_test.py; exit 77 = skipped when chromium is not installed).
# Debian's interpreter first: a python3 earlier on PATH (pyenv, venv) may lack numpy.
if(TARGET chaindyn-server)
  find_program(CHAINDYN_TEST_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
  find_program(CHAINDYN_TEST_PYTHON3 python3)
  if(CHAINDYN_TEST_PYTHON3)
    add_test(NAME browser_view
             COMMAND ${CHAINDYN_TEST_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/view_test.py $<TARGET_FILE:chaindyn-server>)
    set_tests_properties(browser_view PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 240 PROCESSORS 2)
  endif()
endif()
