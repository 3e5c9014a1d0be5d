# framegraph-bench: Google Benchmark program; tf2 comparisons when libtf2-dev is present.
find_package(benchmark REQUIRED)
add_executable(framegraph-bench framegraph_bench.cc rotation_bench.cc)
target_link_libraries(framegraph-bench PRIVATE framegraph::core benchmark::benchmark Threads::Threads)
framegraph_set_warnings(framegraph-bench)

# ROS 1 tf2 (cmake/FramegraphTf2.cmake, included by tests/) as the side-by-side baseline.
if(TARGET framegraph_bench_tf2)
  target_compile_definitions(framegraph-bench PRIVATE FRAMEGRAPH_BENCH_WITH_TF2=1)
  target_link_libraries(framegraph-bench PRIVATE framegraph_bench_tf2)
endif()
