# CLI integration tests: shell scripts that start real framegraphd and framegraph processes on
# loopback, each on a DDS domain it claims for itself (lib.sh, tests/testing/test_domain.sh).
if(NOT TARGET framegraphd OR NOT TARGET framegraph)
  return()
endif()
set(cli_integration_tests health lookup publish frames monitor stats demo batch example record algebra shm)
foreach(name IN LISTS cli_integration_tests)
  add_test(NAME cli_${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${name}_test.sh)
  set_tests_properties(cli_${name} PROPERTIES
    LABELS integration
    TIMEOUT 120
    ENVIRONMENT "FRAMEGRAPH_BIN=${PROJECT_BINARY_DIR}/bin")
endforeach()
