# DDS Security tests (label security; docs/security.md): real framegraphd and framegraph processes on
# loopback, each test on DDS domains it claims, with the PKI that deploy/security/make-pki.sh makes.
# The PKI is made once per ctest run by the fixture security_pki (make_test_pki.sh) and removed at
# its end; every security test requires it, so `ctest -R security_lookup` makes it too.
if(NOT TARGET framegraphd OR NOT TARGET framegraph)
  return()
endif()

set(security_pki_dir ${CMAKE_CURRENT_BINARY_DIR}/pki)
add_test(NAME security_make_pki COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/make_test_pki.sh ${security_pki_dir})
set_tests_properties(security_make_pki PROPERTIES FIXTURES_SETUP security_pki LABELS security TIMEOUT 300)
add_test(NAME security_remove_pki COMMAND ${CMAKE_COMMAND} -E rm -rf ${security_pki_dir})
set_tests_properties(security_remove_pki PROPERTIES FIXTURES_CLEANUP security_pki LABELS security)

set(security_shell_tests authenticated unauthenticated foreign_ca roles authorization expired rogue_server encrypted
                          binaries)
foreach(name IN LISTS security_shell_tests)
  add_test(NAME security_${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${name}_test.sh)
  set_tests_properties(security_${name} PROPERTIES
    LABELS security
    TIMEOUT 240
    FIXTURES_REQUIRED security_pki
    ENVIRONMENT "FRAMEGRAPH_BIN=${PROJECT_BINARY_DIR}/bin;FRAMEGRAPH_SECURITY_PKI=${security_pki_dir}")
endforeach()
# The capture test skips (77) where tcpdump cannot capture on lo (not root, no CAP_NET_RAW).
set_tests_properties(security_encrypted PROPERTIES SKIP_RETURN_CODE 77)

# What the server's authorization rests on: which identity wrote a request
# (transport/authenticated_subject.h), against live participants. OpenSSL (libssl-dev, a build
# package: transport needs it) reads the certificates' own subjects for the comparison.
find_package(OpenSSL REQUIRED)
add_executable(framegraph_security_test request_subject_test.cc)
target_link_libraries(framegraph_security_test PRIVATE framegraph::transport framegraph::testing OpenSSL::Crypto
                                                       GTest::gtest GTest::gtest_main)
target_compile_definitions(framegraph_security_test PRIVATE FRAMEGRAPH_CLI="$<TARGET_FILE:framegraph>")
add_dependencies(framegraph_security_test framegraph)
framegraph_set_warnings(framegraph_security_test)
gtest_discover_tests(framegraph_security_test DISCOVERY_TIMEOUT 60 PROPERTIES
  LABELS security TIMEOUT 120 FIXTURES_REQUIRED security_pki
  ENVIRONMENT FRAMEGRAPH_SECURITY_PKI=${security_pki_dir})
