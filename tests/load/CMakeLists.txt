# framegraph-load (the load generator), its consumer-cost companion framegraph-tf2-listener, the
# in-process scale/memory probe framegraph-scale, and the ctest load test (label `load`).
add_executable(framegraph-load load_main.cc)
target_link_libraries(framegraph-load PRIVATE framegraph::client framegraph::transport CLI11::CLI11 Threads::Threads)
framegraph_set_warnings(framegraph-load)
# --server spawn starts the framegraphd next to this binary.
add_dependencies(framegraph-load framegraphd)

add_executable(framegraph-tf2-listener tf2_listener.cc)
target_link_libraries(framegraph-tf2-listener PRIVATE framegraph::transport framegraph::core Threads::Threads)
framegraph_set_warnings(framegraph-tf2-listener)

add_executable(framegraph-scale scale_main.cc)
target_link_libraries(framegraph-scale PRIVATE framegraph::core)
framegraph_set_warnings(framegraph-scale)

# tf2::BufferCore (ROS 1) through the C++17 wrapper of tests/bench, when it was found there.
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
