# ROS 1 tf2::BufferCore (Debian libtf2-dev) as the reference implementation: the benchmarks'
# BM_Tf2_* baselines, the load tools' tf2 models and the unit tests' cross-check all use it
# through one C++17 wrapper, target framegraph_bench_tf2 (tests/bench/tf2_baseline.h).
#
# Its catkin CMake config cannot be used here: find_package(tf2) recurses into tf2_msgs -> genmsg,
# which requires catkin and fails the configure hard (not a QUIET failure). So the headers and
# libraries are located directly. Without them everything still builds; what needs tf2 says so
# (a status line here, GTEST_SKIP in the cross-check, no BM_Tf2_* benchmarks).
find_path(FRAMEGRAPH_TF2_INCLUDE_DIR tf2/buffer_core.h)
find_path(FRAMEGRAPH_GEOMETRY_MSGS_INCLUDE_DIR geometry_msgs/TransformStamped.h)
find_library(FRAMEGRAPH_TF2_LIBRARY tf2)
find_library(FRAMEGRAPH_ROSTIME_LIBRARY rostime)
find_library(FRAMEGRAPH_CONSOLE_BRIDGE_LIBRARY console_bridge)
if(FRAMEGRAPH_TF2_INCLUDE_DIR AND FRAMEGRAPH_GEOMETRY_MSGS_INCLUDE_DIR AND FRAMEGRAPH_TF2_LIBRARY
   AND FRAMEGRAPH_ROSTIME_LIBRARY)
  message(STATUS "tf2 found (${FRAMEGRAPH_TF2_LIBRARY}): building the tf2 cross-check test and the BM_Tf2_* baselines")
  # ROS 1 message headers use std::allocator<void>::rebind, gone in C++20: the wrapper is C++17.
  # tf2's headers are SYSTEM includes so their warnings do not trip -Werror in our code.
  add_library(framegraph_bench_tf2 STATIC ${PROJECT_SOURCE_DIR}/tests/bench/tf2_baseline.cc)
  set_target_properties(framegraph_bench_tf2 PROPERTIES CXX_STANDARD 17)
  target_include_directories(framegraph_bench_tf2 SYSTEM PRIVATE ${FRAMEGRAPH_TF2_INCLUDE_DIR}
                             ${FRAMEGRAPH_GEOMETRY_MSGS_INCLUDE_DIR})
  target_include_directories(framegraph_bench_tf2 INTERFACE ${PROJECT_SOURCE_DIR}/tests/bench)
  target_link_libraries(framegraph_bench_tf2 PRIVATE ${FRAMEGRAPH_TF2_LIBRARY} ${FRAMEGRAPH_ROSTIME_LIBRARY})
  if(FRAMEGRAPH_CONSOLE_BRIDGE_LIBRARY)
    target_link_libraries(framegraph_bench_tf2 PRIVATE ${FRAMEGRAPH_CONSOLE_BRIDGE_LIBRARY})
  endif()
  framegraph_set_warnings(framegraph_bench_tf2)
else()
  message(STATUS "tf2 not found (Debian libtf2-dev, scripts/setup.sh installs it): the tf2 cross-check test "
                 "will SKIP and the BM_Tf2_* baselines are not built")
endif()
