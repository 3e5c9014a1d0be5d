# The framegraph CLI. `batch --local` and `convert` use the core only; the DDS client library
# (framegraph::client) joins here with the service.
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cc)
add_executable(framegraph ${cli_sources})
target_link_libraries(framegraph PRIVATE framegraph::core CLI11::CLI11 nlohmann_json::nlohmann_json)
framegraph_set_warnings(framegraph)
