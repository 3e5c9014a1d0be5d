# framegraph-load (the load generator), its consumer-cost companion framegraph-tf2-listener, the
# in-process scale/memory probe framegraph-scale, and the ctest load tests (label `load`).

# The load tool in pieces (load_main.cc lists them), as a library its unit tests link.
add_library(framegraph_load_lib STATIC checker.cc clients.cc machine.cc options.cc publisher.cc report.cc run.cc
                                       server_launcher.cc worker.cc)
target_link_libraries(framegraph_load_lib PUBLIC framegraph::client framegraph::transport framegraph::testing CLI11::CLI11
                                                 nlohmann_json::nlohmann_json Threads::Threads)
target_include_directories(framegraph_load_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
framegraph_set_warnings(framegraph_load_lib)

add_executable(framegraph-load load_main.cc)
target_link_libraries(framegraph-load PRIVATE framegraph_load_lib)
framegraph_set_warnings(framegraph-load)
# --server spawn starts the framegraphd next to this binary.
add_dependencies(framegraph-load framegraphd)

add_executable(framegraph-tf2-listener tf2_listener.cc)
target_link_libraries(framegraph-tf2-listener PRIVATE framegraph::transport framegraph::core Threads::Threads)
framegraph_set_warnings(framegraph-tf2-listener)

add_executable(framegraph-scale scale_main.cc)
target_link_libraries(framegraph-scale PRIVATE framegraph::core)
framegraph_set_warnings(framegraph-scale)

# The kernel's UDP round trip on loopback, the floor under ddsperf's (tests/load/placement.sh).
add_executable(framegraph-udp-floor udp_floor.cc)
target_link_libraries(framegraph-udp-floor PRIVATE Threads::Threads)
framegraph_set_warnings(framegraph-udp-floor)

# What one cache line costs to move between two CPUs (tests/load/placement.sh).
add_executable(framegraph-cache-bounce cache_bounce.cc)
target_link_libraries(framegraph-cache-bounce PRIVATE Threads::Threads)
framegraph_set_warnings(framegraph-cache-bounce)

# tf2::BufferCore (ROS 1) through the C++17 wrapper (cmake/FramegraphTf2.cmake), when it was found.
if(TARGET framegraph_bench_tf2)
  target_link_libraries(framegraph-tf2-listener PRIVATE framegraph_bench_tf2)
  target_compile_definitions(framegraph-tf2-listener PRIVATE FRAMEGRAPH_LOAD_WITH_TF2=1)
  target_link_libraries(framegraph-scale PRIVATE framegraph_bench_tf2)
  target_compile_definitions(framegraph-scale PRIVATE FRAMEGRAPH_LOAD_WITH_TF2=1)
endif()

# The load test: 8 concurrent client processes against a spawned server with a live publisher,
# mixed requests, every reply checked. Correctness only (--check): no wrong answer, error,
# timeout, foreign or late reply, no lost transform, server healthy at the end. Never timing.
# The domain is claimed for the run (tests/testing/with_test_domain.sh replaces @DOMAIN@).
set(with_test_domain ${PROJECT_SOURCE_DIR}/tests/testing/with_test_domain.sh)
add_test(NAME load.concurrent_clients_mixed
         COMMAND ${with_test_domain} $<TARGET_FILE:framegraph-load> --server spawn --domain @DOMAIN@ --clients 8 --mix mixed --frames 40 --publish-hz 50
                 --duration 5 --timeout-ms 10000 --check)
set_tests_properties(load.concurrent_clients_mixed PROPERTIES LABELS load TIMEOUT 90
                     ENVIRONMENT "CYCLONEDDS_URI=file://${CMAKE_CURRENT_SOURCE_DIR}/loopback.xml")
# The same check with callback-style calls, 4 in flight per client: replies interleave within a
# client, completions send from Cyclone's receive thread, and throttled sends are retried.
add_test(NAME load.pipelined_callback_clients
         COMMAND ${with_test_domain} $<TARGET_FILE:framegraph-load> --server spawn --domain @DOMAIN@ --clients 8 --api callback --pipeline 4 --mix mixed
                 --frames 40 --publish-hz 50 --duration 4 --timeout-ms 10000 --check)
set_tests_properties(load.pipelined_callback_clients PROPERTIES LABELS load TIMEOUT 90
                     ENVIRONMENT "CYCLONEDDS_URI=file://${CMAKE_CURRENT_SOURCE_DIR}/loopback.xml")

# The fairness run's machinery (--flooder: two phases, the second beside one flooding client),
# checked for correctness only: every reply of both phases right, nothing lost. Never timing.
add_test(NAME load.flooder_phases_checked
         COMMAND ${with_test_domain} $<TARGET_FILE:framegraph-load> --server spawn --domain @DOMAIN@ --clients 3 --flooder
                 --flooder-batch-size 256 --flooder-pipeline 2 --mix mixed --frames 20 --publish-hz 50 --duration 2
                 --timeout-ms 10000 --check)
set_tests_properties(load.flooder_phases_checked PROPERTIES LABELS load TIMEOUT 90
                     ENVIRONMENT "CYCLONEDDS_URI=file://${CMAKE_CURRENT_SOURCE_DIR}/loopback.xml")

# The UDP floor probe measures and reports (never judges) a time; these check that it runs,
# prints its JSON, and refuses bad options with exit 2.
add_test(NAME load.udp_floor_runs COMMAND framegraph-udp-floor --round-trips 2000 --bytes 64)
set_tests_properties(load.udp_floor_runs PROPERTIES LABELS load TIMEOUT 60
                     PASS_REGULAR_EXPRESSION "\"round_trips\": 1800, \"bytes\": 64, .*\"rt_p50_us\": [0-9]")
add_test(NAME load.udp_floor_refuses_bad_options COMMAND framegraph-udp-floor --bytes 0)
set_tests_properties(load.udp_floor_refuses_bad_options PROPERTIES LABELS load TIMEOUT 30
                     PASS_REGULAR_EXPRESSION "--bytes needs an integer in \\[1, 1400\\], got '0'")

add_test(NAME load.cache_bounce_runs COMMAND framegraph-cache-bounce --turns 2000)
set_tests_properties(load.cache_bounce_runs PROPERTIES LABELS load TIMEOUT 60
                     PASS_REGULAR_EXPRESSION "\"turns\": 2000, \"round_trip_ns\": [0-9]+, \"one_way_ns\": [0-9]")
add_test(NAME load.cache_bounce_refuses_bad_options COMMAND framegraph-cache-bounce --cpus 0,0)
set_tests_properties(load.cache_bounce_refuses_bad_options PROPERTIES LABELS load TIMEOUT 30
                     PASS_REGULAR_EXPRESSION "--cpus needs two different CPUs")

# Unit tests of the load tool's pieces (no DDS): the checker, the counter arithmetic, the worker
# handshake's encoding, the options and the report's keys.
add_executable(framegraph_load_test load_test.cc)
target_link_libraries(framegraph_load_test PRIVATE framegraph_load_lib GTest::gtest GTest::gtest_main)
framegraph_set_warnings(framegraph_load_test)
gtest_discover_tests(framegraph_load_test PROPERTIES ENVIRONMENT "${framegraph_gtest_env}" LABELS unit DISCOVERY_TIMEOUT 60)
# The container image builds only framegraph_unit_tests and then runs every unit-labelled test.
add_dependencies(framegraph_unit_tests framegraph_load_test)
