# framegraph::client — the C++ client library of framegraphd (client/include/framegraph/client/client.h).
add_library(framegraph_client STATIC src/client.cc)
add_library(framegraph::client ALIAS framegraph_client)
target_include_directories(framegraph_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(framegraph_client PUBLIC framegraph::transport framegraph::core)
framegraph_set_warnings(framegraph_client)

add_executable(framegraph-example-minimal examples/minimal.cc)
target_link_libraries(framegraph-example-minimal PRIVATE framegraph::client)
framegraph_set_warnings(framegraph-example-minimal)

# The framegraph CLI. `batch --local` and `convert` use the core only; the DDS client library
# (framegraph::client) joins here with the service.
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cc)
add_executable(framegraph ${cli_sources})
target_link_libraries(framegraph PRIVATE framegraph::core CLI11::CLI11 nlohmann_json::nlohmann_json)
framegraph_set_warnings(framegraph)
