# framegraph-bench: Google Benchmark program; tf2 comparisons when libtf2-dev is present.
find_package(benchmark REQUIRED)
add_executable(framegraph-bench framegraph_bench.cc)
target_link_libraries(framegraph-bench PRIVATE framegraph::core benchmark::benchmark Threads::Threads)
framegraph_set_warnings(framegraph-bench)

# ROS 1 tf2 (Debian libtf2-dev) as the side-by-side baseline. Its catkin CMake config cannot be
# used here: find_package(tf2) recurses into tf2_msgs -> genmsg, which requires catkin and fails
# the configure hard (not a QUIET failure). So the headers and libraries are located directly.
# tf2's headers are SYSTEM includes so their warnings do not trip -Werror in our code.
find_path(FRAMEGRAPH_TF2_INCLUDE_DIR tf2/buffer_core.h)
find_path(FRAMEGRAPH_GEOMETRY_MSGS_INCLUDE_DIR geometry_msgs/TransformStamped.h)
find_library(FRAMEGRAPH_TF2_LIBRARY tf2)
find_library(FRAMEGRAPH_ROSTIME_LIBRARY rostime)
find_library(FRAMEGRAPH_CONSOLE_BRIDGE_LIBRARY console_bridge)
if(FRAMEGRAPH_TF2_INCLUDE_DIR AND FRAMEGRAPH_GEOMETRY_MSGS_INCLUDE_DIR AND FRAMEGRAPH_TF2_LIBRARY
   AND FRAMEGRAPH_ROSTIME_LIBRARY)
  message(STATUS "framegraph-bench: tf2 found (${FRAMEGRAPH_TF2_LIBRARY}), building the BM_Tf2_* baselines")
  # ROS 1 message headers use std::allocator<void>::rebind, gone in C++20: the wrapper is C++17.
  add_library(framegraph_bench_tf2 STATIC tf2_baseline.cc)
  set_target_properties(framegraph_bench_tf2 PROPERTIES CXX_STANDARD 17)
  target_include_directories(framegraph_bench_tf2 SYSTEM PRIVATE ${FRAMEGRAPH_TF2_INCLUDE_DIR}
                             ${FRAMEGRAPH_GEOMETRY_MSGS_INCLUDE_DIR})
  target_link_libraries(framegraph_bench_tf2 PRIVATE ${FRAMEGRAPH_TF2_LIBRARY} ${FRAMEGRAPH_ROSTIME_LIBRARY})
  if(FRAMEGRAPH_CONSOLE_BRIDGE_LIBRARY)
    target_link_libraries(framegraph_bench_tf2 PRIVATE ${FRAMEGRAPH_CONSOLE_BRIDGE_LIBRARY})
  endif()
  framegraph_set_warnings(framegraph_bench_tf2)
  target_compile_definitions(framegraph-bench PRIVATE FRAMEGRAPH_BENCH_WITH_TF2=1)
  target_link_libraries(framegraph-bench PRIVATE framegraph_bench_tf2)
  target_include_directories(framegraph_bench_tf2 INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
  # The unit tests cross-check FrameGraph against tf2 on random scenarios through the same wrapper.
  if(TARGET framegraph_core_test)
    target_link_libraries(framegraph_core_test PRIVATE framegraph_bench_tf2)
    target_compile_definitions(framegraph_core_test PRIVATE FRAMEGRAPH_TEST_WITH_TF2=1)
  endif()
else()
  message(STATUS "framegraph-bench: tf2 not found, BM_Tf2_* baselines skipped")
endif()

# framegraph-record-bench: what `framegraph record` keeps up with (live, against the CLI) and the
# recording library's offline write/read/load rates. Figures only (docs/recording.md).
add_executable(framegraph-record-bench record_bench.cc)
target_link_libraries(framegraph-record-bench PRIVATE framegraph::recording framegraph::transport framegraph::testing)
target_compile_definitions(framegraph-record-bench PRIVATE FRAMEGRAPH_CLI_PATH="$<TARGET_FILE:framegraph>")
add_dependencies(framegraph-record-bench framegraph)
framegraph_set_warnings(framegraph-record-bench)
