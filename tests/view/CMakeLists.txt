coadm_add_test(viewer_test.cpp coadm_view coadm_sim)
# The viewer in a real browser (Debian's chromium, puppeteer-core from
# viewer/node_modules): tests/view/browser_test.mjs.
add_test(NAME view_browser_test
  COMMAND ${COADM_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser_test.mjs
          --coadm $<TARGET_FILE:coadm> --work ${CMAKE_CURRENT_BINARY_DIR}/browser_test)
set_tests_properties(view_browser_test PROPERTIES TIMEOUT 600)
