# CLI integration tests: shell scripts that start real framegraphd and framegraph processes on
# loopback, each on its own DDS domain (100-129; the server's own tests use 40-99).
if(NOT TARGET framegraphd OR NOT TARGET framegraph)
  return()
endif()
set(cli_integration_tests health:100 lookup:101 publish:102 frames:103 monitor:104 stats:105 demo:106 batch:107 example:108)
foreach(entry IN LISTS cli_integration_tests)
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 name)
  list(GET parts 1 domain)
  add_test(NAME cli_${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${name}_test.sh)
  set_tests_properties(cli_${name} PROPERTIES
    LABELS integration
    TIMEOUT 120
    ENVIRONMENT "FRAMEGRAPH_BIN=${PROJECT_BINARY_DIR}/bin;FRAMEGRAPH_TEST_DOMAIN=${domain}")
endforeach()
