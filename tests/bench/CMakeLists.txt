# framegraph-bench: Google Benchmark program; tf2 comparisons when libtf2-dev is present.
find_package(benchmark REQUIRED)
add_executable(framegraph-bench framegraph_bench.cc rotation_bench.cc)
target_link_libraries(framegraph-bench PRIVATE framegraph::core framegraph::transport benchmark::benchmark Threads::Threads)
framegraph_set_warnings(framegraph-bench)

# ROS 1 tf2 (cmake/FramegraphTf2.cmake, included by tests/) as the side-by-side baseline.
if(TARGET framegraph_bench_tf2)
  target_compile_definitions(framegraph-bench PRIVATE FRAMEGRAPH_BENCH_WITH_TF2=1)
  target_link_libraries(framegraph-bench PRIVATE framegraph_bench_tf2)
endif()

# framegraph-record-bench: what `framegraph record` keeps up with (live, against the CLI) and the
# recording library's offline write/read/load rates. Figures only (docs/recording.md).
add_executable(framegraph-record-bench record_bench.cc)
target_link_libraries(framegraph-record-bench PRIVATE framegraph::recording framegraph::transport framegraph::testing)
target_compile_definitions(framegraph-record-bench PRIVATE FRAMEGRAPH_CLI_PATH="$<TARGET_FILE:framegraph>")
add_dependencies(framegraph-record-bench framegraph)
framegraph_set_warnings(framegraph-record-bench)
