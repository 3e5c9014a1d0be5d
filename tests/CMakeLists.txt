find_package(GTest REQUIRED)
include(GoogleTest)

# Shared test support (header-only): test_domain.h claims DDS domain ids unique on this machine;
# server_process.h starts and stops a framegraphd (integration tests, benchmarks, framegraph-load).
add_library(framegraph_testing INTERFACE)
target_include_directories(framegraph_testing INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/testing/include)
add_library(framegraph::testing ALIAS framegraph_testing)

# ::testing::TempDir() for every GoogleTest program run by ctest: a directory of this build tree,
# not /tmp, so that two suites (two clones, two build trees) never write the same file
# (e.g. service_test's fg_pose_streams.json). GoogleTest reads TEST_TMPDIR.
set(FRAMEGRAPH_TEST_TMPDIR ${PROJECT_BINARY_DIR}/test-tmp)
file(MAKE_DIRECTORY ${FRAMEGRAPH_TEST_TMPDIR})
set(framegraph_gtest_env "TEST_TMPDIR=${FRAMEGRAPH_TEST_TMPDIR}/")

# Unit tests of the core: one binary, every file tests/unit/core/*_test.cc.
file(GLOB core_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/core/*_test.cc)
if(core_test_sources)
  add_executable(framegraph_core_test ${core_test_sources})
  target_link_libraries(framegraph_core_test PRIVATE framegraph::core GTest::gtest GTest::gmock GTest::gtest_main)
  framegraph_set_warnings(framegraph_core_test)
  # rotation_test.cc cross-checks against Debian's scipy (/usr/bin/python3) with this script.
  target_compile_definitions(framegraph_core_test PRIVATE
    FRAMEGRAPH_SCIPY_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/unit/core/scipy_crosscheck.py")
  gtest_discover_tests(framegraph_core_test PROPERTIES ENVIRONMENT "${framegraph_gtest_env}" LABELS unit DISCOVERY_TIMEOUT 60)
endif()

# tf2 as the reference (framegraph_bench_tf2, when libtf2-dev is installed): the core tests
# cross-check FrameGraph against it on random scenarios, and GTEST_SKIP that test without it.
include(${PROJECT_SOURCE_DIR}/cmake/FramegraphTf2.cmake)
if(TARGET framegraph_bench_tf2 AND TARGET framegraph_core_test)
  target_link_libraries(framegraph_core_test PRIVATE framegraph_bench_tf2)
  target_compile_definitions(framegraph_core_test PRIVATE FRAMEGRAPH_TEST_WITH_TF2=1)
endif()

# Unit tests of the recording library (MCAP writer/reader, CRC-32, CDR codec, loader): no DDS.
file(GLOB recording_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/recording/*_test.cc)
if(recording_test_sources)
  add_executable(framegraph_recording_test ${recording_test_sources})
  target_link_libraries(framegraph_recording_test PRIVATE framegraph::recording GTest::gtest GTest::gmock
                                                          GTest::gtest_main)
  framegraph_set_warnings(framegraph_recording_test)
  gtest_discover_tests(framegraph_recording_test PROPERTIES ENVIRONMENT "${framegraph_gtest_env}" LABELS unit DISCOVERY_TIMEOUT 60)
endif()

# Unit tests of the client libraries (the JSON-lines codec, the call engine and its executor):
# tests/unit/client/*_test.cc. The engine's tests run a scripted server over DDS on loopback, on a
# domain this process claims; the executor's read its internal header from client/src.
file(GLOB client_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/client/*_test.cc)
if(client_test_sources)
  add_executable(framegraph_client_test ${client_test_sources})
  target_link_libraries(framegraph_client_test PRIVATE framegraph::json framegraph::client framegraph::transport
                                                       framegraph::core framegraph::testing GTest::gtest GTest::gmock
                                                       GTest::gtest_main)
  target_include_directories(framegraph_client_test PRIVATE ${PROJECT_SOURCE_DIR}/client/src)
  framegraph_set_warnings(framegraph_client_test)
  gtest_discover_tests(framegraph_client_test PROPERTIES ENVIRONMENT "${framegraph_gtest_env}" LABELS unit DISCOVERY_TIMEOUT 60)
endif()

if(FRAMEGRAPH_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# CLI-level tests: run the built `framegraph` binary on scripted input (tests/data/) and check
# replies, stdout/stderr and exit codes.
add_executable(framegraph_cli_test cli/cli_test.cc)
target_link_libraries(framegraph_cli_test PRIVATE nlohmann_json::nlohmann_json GTest::gtest GTest::gmock GTest::gtest_main)
target_compile_definitions(framegraph_cli_test PRIVATE FRAMEGRAPH_CLI="$<TARGET_FILE:framegraph>"
                                                       FRAMEGRAPH_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
add_dependencies(framegraph_cli_test framegraph)
framegraph_set_warnings(framegraph_cli_test)
gtest_discover_tests(framegraph_cli_test PROPERTIES ENVIRONMENT "${framegraph_gtest_env}" LABELS cli DISCOVERY_TIMEOUT 60)

# Unit tests of the transport (DDS on loopback, each test process on a domain it claims).
file(GLOB transport_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/transport/*_test.cc)
if(transport_test_sources)
  add_executable(framegraph_transport_test ${transport_test_sources})
  target_link_libraries(framegraph_transport_test PRIVATE framegraph::transport framegraph::testing GTest::gtest
                                                          GTest::gmock GTest::gtest_main)
  # wire_view_test.cc tests the transport's internal RequestView and ReplyView (transport/src).
  target_include_directories(framegraph_transport_test PRIVATE ${PROJECT_SOURCE_DIR}/transport/src)
  framegraph_set_warnings(framegraph_transport_test)
  gtest_discover_tests(framegraph_transport_test PROPERTIES ENVIRONMENT "${framegraph_gtest_env}" LABELS unit DISCOVERY_TIMEOUT 60)
endif()

# Integration tests: real framegraphd processes on loopback, one claimed domain id per test.
file(GLOB integration_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/integration/*_test.cc)
if(integration_test_sources)
  add_executable(framegraph_integration_test ${integration_test_sources})
  # civetweb: http_test.cc reads framegraphd's HTTP endpoint with civetweb's client (testing/http_get.h).
  target_link_libraries(framegraph_integration_test PRIVATE framegraph::client framegraph::json framegraph::transport
                                                            framegraph::recording framegraph::testing Civetweb::civetweb
                                                            GTest::gtest GTest::gtest_main)
  # framegraph-abuse-client: the flooding, lying and vanishing peers of abuse_test.cc and
  # tests/bench/abuse.sh, as a process of its own.
  add_executable(framegraph-abuse-client ${CMAKE_CURRENT_SOURCE_DIR}/integration/abuse_client.cc)
  target_link_libraries(framegraph-abuse-client PRIVATE framegraph::client framegraph::transport)
  framegraph_set_warnings(framegraph-abuse-client)
  target_compile_definitions(framegraph_integration_test PRIVATE FRAMEGRAPHD_PATH="$<TARGET_FILE:framegraphd>"
                             FRAMEGRAPH_ABUSE_CLIENT_PATH="$<TARGET_FILE:framegraph-abuse-client>"
                             FRAMEGRAPH_CLI_PATH="$<TARGET_FILE:framegraph>"
                             FRAMEGRAPH_FOXGLOVE_CHECK="${CMAKE_CURRENT_SOURCE_DIR}/integration/recording/foxglove_check.cjs")
  add_dependencies(framegraph_integration_test framegraphd framegraph-abuse-client framegraph)
  framegraph_set_warnings(framegraph_integration_test)
  gtest_discover_tests(framegraph_integration_test PROPERTIES ENVIRONMENT "${framegraph_gtest_env}" LABELS integration TIMEOUT 60 DISCOVERY_TIMEOUT 60)
endif()

# framegraph-service-bench: client round trip against framegraphd (compare with ddsperf ping/pong).
add_executable(framegraph-service-bench ${CMAKE_CURRENT_SOURCE_DIR}/bench/service_latency.cc)
target_link_libraries(framegraph-service-bench PRIVATE framegraph::client framegraph::transport framegraph::testing)
target_compile_definitions(framegraph-service-bench PRIVATE FRAMEGRAPHD_PATH="$<TARGET_FILE:framegraphd>")
add_dependencies(framegraph-service-bench framegraphd)
framegraph_set_warnings(framegraph-service-bench)

# Unit tests of the server library (no DDS).
file(GLOB server_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/server/*_test.cc)
if(server_test_sources)
  add_executable(framegraph_server_test ${server_test_sources})
  # civetweb: http_server_test.cc talks to the server with civetweb's client (testing/http_get.h).
  target_link_libraries(framegraph_server_test PRIVATE framegraph::server_lib framegraph::testing Civetweb::civetweb
                                                       nlohmann_json::nlohmann_json GTest::gtest GTest::gmock GTest::gtest_main)
  target_compile_definitions(framegraph_server_test PRIVATE FRAMEGRAPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  framegraph_set_warnings(framegraph_server_test)
  gtest_discover_tests(framegraph_server_test PROPERTIES ENVIRONMENT "${framegraph_gtest_env}" LABELS unit DISCOVERY_TIMEOUT 60)
endif()

# Integration tests of the framegraph CLI against real framegraphd processes (label integration).
add_subdirectory(integration/cli)
# framegraphd's status page in a headless browser (label integration).
add_subdirectory(integration/http)

# framegraph_unit_tests builds every unit-test program of this directory (framegraph_<lib>_test,
# except the CLI and integration ones): the container image builds only this and the binaries.
get_property(framegraph_test_dir_targets DIRECTORY PROPERTY BUILDSYSTEM_TARGETS)
set(framegraph_unit_test_targets ${framegraph_test_dir_targets})
list(FILTER framegraph_unit_test_targets INCLUDE REGEX "^framegraph_.*_test$")
list(FILTER framegraph_unit_test_targets EXCLUDE REGEX "^framegraph_(cli|integration)_test$")
add_custom_target(framegraph_unit_tests)
if(framegraph_unit_test_targets)
  add_dependencies(framegraph_unit_tests ${framegraph_unit_test_targets})
endif()

# The container deployment test (deploy/, docs/deploy.md): builds the image (whose build stage runs
# the unit tests), runs the compose stack and the Pod manifest, and queries them with this build's
# CLI. Minutes, not seconds, and it needs root podman: label `container`, run alone. Exit 77 (skip)
# only when podman cannot run at all. `ctest -LE container` leaves it out.
option(FRAMEGRAPH_CONTAINER_TEST "Register the container deployment test (label container)" ON)
if(FRAMEGRAPH_CONTAINER_TEST)
  add_test(NAME container_deploy COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/container/run.sh $<TARGET_FILE:framegraph>)
  # 1800 s: a cold run (no cached base image or build layers) compiles the whole tree inside the
  # image without ccache; on a loaded 2-core machine one run took 2026 s, so 900 s was too tight.
  set_tests_properties(container_deploy PROPERTIES LABELS container TIMEOUT 1800 RUN_SERIAL TRUE SKIP_RETURN_CODE 77)
endif()

# A short fuzz run (label fuzz): scripts/fuzz.sh builds every fuzz/ target with clang into a
# build directory of its own (never this one: the main build is g++) and runs each for 20 s on its
# seed corpus; a finding fails the test and keeps the input. Exit 77 (skip) without clang or
# libFuzzer. Cost: the first run compiles core and recording with clang and the sanitizers (about
# 2.5 CPU-minutes); later runs reuse that build directory (about 25 s in all).
option(FRAMEGRAPH_FUZZ_TEST "Register the short fuzz run (label fuzz)" ON)
if(FRAMEGRAPH_FUZZ_TEST)
  add_test(NAME fuzz.short_run
           COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/fuzz.sh --seconds 20 --build-dir ${PROJECT_BINARY_DIR}/fuzz-clang)
  set_tests_properties(fuzz.short_run PROPERTIES LABELS fuzz TIMEOUT 1800 SKIP_RETURN_CODE 77)
endif()

# Load generator, consumer-cost and scale probes, and the ctest load tests (label load).
add_subdirectory(load)

# The wire contract is portable: another vendor's IDL generator takes every .idl verbatim.
add_test(NAME idl.fastddsgen_accepts_the_contract
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/idl/fastddsgen_test.sh ${PROJECT_SOURCE_DIR}/idl)
set_tests_properties(idl.fastddsgen_accepts_the_contract PROPERTIES LABELS unit TIMEOUT 120 SKIP_RETURN_CODE 77)

# DDS Security: the PKI of deploy/security/make-pki.sh end to end (label security, docs/security.md).
add_subdirectory(security)

# Fault tests (issue 13 §5, label fault): replicas killed (-9) and stopped (SIGSTOP) under load, on
# loopback, each bounded to 60 s and stopping every process it starts.
file(GLOB fault_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fault/*_test.cc)
if(fault_test_sources)
  add_executable(framegraph_fault_test ${fault_test_sources})
  target_link_libraries(framegraph_fault_test PRIVATE framegraph::client framegraph::transport framegraph::testing
                                             Civetweb::civetweb GTest::gtest
                                             GTest::gtest_main)
  target_compile_definitions(framegraph_fault_test PRIVATE FRAMEGRAPHD_PATH="$<TARGET_FILE:framegraphd>")
  add_dependencies(framegraph_fault_test framegraphd)
  framegraph_set_warnings(framegraph_fault_test)
  gtest_discover_tests(framegraph_fault_test PROPERTIES ENVIRONMENT "${framegraph_gtest_env}" LABELS fault TIMEOUT 60 DISCOVERY_TIMEOUT 60)
endif()
# Network partitions between replicas in network namespaces (root / CAP_NET_ADMIN; exit 77 without):
# link cuts, healing and convergence; delay (tests/fault/delay_wire.py, TAPs: no netem needed) and
# loss (iptables). Private 10.231.0.x addresses inside the namespaces only.
add_test(NAME fault.netns_partitions
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fault/netns_test.sh $<TARGET_FILE:framegraphd> $<TARGET_FILE:framegraph>)
set_tests_properties(fault.netns_partitions PROPERTIES LABELS fault TIMEOUT 60 SKIP_RETURN_CODE 77)

# The frame-graph segment (core/segment.h) over plain memory, and over POSIX shared memory
# (transport/shm.h): tests/unit/segment/*_test.cc. They read core's private slot layout.
file(GLOB segment_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/segment/*_test.cc)
if(segment_test_sources)
  add_executable(framegraph_segment_test ${segment_test_sources})
  target_link_libraries(framegraph_segment_test PRIVATE framegraph::json framegraph::core GTest::gtest GTest::gtest_main)
  target_include_directories(framegraph_segment_test PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
  target_compile_definitions(framegraph_segment_test PRIVATE FRAMEGRAPH_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
  framegraph_set_warnings(framegraph_segment_test)
  gtest_discover_tests(framegraph_segment_test PROPERTIES ENVIRONMENT "${framegraph_gtest_env}" LABELS unit DISCOVERY_TIMEOUT 60)
endif()
