# framegraph::proto — configuration and snapshot schemas. protobuf_generate runs here so that includes read
# "framegraph/config.pb.h" (its default -I is CMAKE_CURRENT_SOURCE_DIR, this folder).
add_library(framegraph_proto STATIC framegraph/config.proto framegraph/snapshot.proto)
protobuf_generate(TARGET framegraph_proto LANGUAGE cpp)
target_include_directories(framegraph_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(framegraph_proto PUBLIC protobuf::libprotobuf)
add_library(framegraph::proto ALIAS framegraph_proto)
