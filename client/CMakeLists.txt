# framegraph::json — the JSON-lines codec of `framegraph batch` (request parsing, reply
# formatting). Used by the CLI for `batch --local` and, with the service, for the remote batch.
add_library(framegraph_json STATIC src/json_codec.cc)
add_library(framegraph::json ALIAS framegraph_json)
target_include_directories(framegraph_json PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# nlohmann stays PRIVATE: the codec's header speaks core types and strings only.
target_link_libraries(framegraph_json PUBLIC framegraph::core PRIVATE nlohmann_json::nlohmann_json)
framegraph_set_warnings(framegraph_json)

# The framegraph CLI: main.cc wires CLI11 subcommands; each subcommand lives in its own
# <name>_command.{h,cc} in cli/ (globbed), so new subcommands add files, not conflicts.
# `batch --local` and `convert` use the core and the codec only; the DDS client library
# (framegraph::client) joins here with the service.
# TEMPORARY (branch batch, until rotation.cc and frame_graph.cc are merged): the CLI cannot link
# without them, so it is only built once they exist. Removed by the merge commit.
if(NOT (EXISTS ${PROJECT_SOURCE_DIR}/core/src/rotation.cc AND EXISTS ${PROJECT_SOURCE_DIR}/core/src/frame_graph.cc))
  message(STATUS "framegraph CLI skipped: core/src/rotation.cc or frame_graph.cc not merged yet")
  return()
endif()
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cc)
add_executable(framegraph ${cli_sources})
target_link_libraries(framegraph PRIVATE framegraph::core framegraph::json CLI11::CLI11)
framegraph_set_warnings(framegraph)
