# framegraph::core — rotations, rigid transforms, the frame graph and the request model.
# Depends on Eigen and the standard library only: no DDS, protobuf, spdlog or I/O.
file(GLOB core_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(framegraph_core STATIC ${core_sources})
add_library(framegraph::core ALIAS framegraph_core)
target_include_directories(framegraph_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(framegraph_core PUBLIC Eigen3::Eigen Threads::Threads)
framegraph_set_warnings(framegraph_core)
