# framegraph::core — rotations, rigid transforms, the frame graph and the request model.
# Depends on Eigen and the standard library only: no DDS, protobuf, spdlog or I/O.
file(GLOB core_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(framegraph_core STATIC ${core_sources})
add_library(framegraph::core ALIAS framegraph_core)
target_include_directories(framegraph_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(framegraph_core PUBLIC Eigen3::Eigen Threads::Threads)
framegraph_set_warnings(framegraph_core)
# The lookup walk (graph_walk.h, instantiated in these two files) without g++'s SLP vectoriser,
# on by default at -O2 since g++ 12: it packs pairs of doubles that were just stored one by one
# (a sample's fields, read through relaxed atomics) into 16-byte loads, which cannot be served by
# store forwarding and stall; Chain10 latest lookups ran 15 % faster without it (same results:
# the vectoriser reorders no arithmetic).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/frame_graph.cc ${CMAKE_CURRENT_SOURCE_DIR}/src/segment.cc
                            PROPERTIES COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU>:-fno-tree-slp-vectorize>")
