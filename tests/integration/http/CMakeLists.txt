# framegraphd's status page in headless Chromium (label integration; skipped, exit 77, without
# chromium). The metrics and health tests are C++ (tests/integration/http_test.cc).
if(NOT TARGET framegraphd OR NOT TARGET framegraph)
  return()
endif()
add_test(NAME http_status_page COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/status_page_test.sh)
set_tests_properties(http_status_page PROPERTIES
  LABELS integration
  TIMEOUT 180
  SKIP_RETURN_CODE 77
  ENVIRONMENT "FRAMEGRAPH_BIN=${PROJECT_BINARY_DIR}/bin")
