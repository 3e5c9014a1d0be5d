# framegraph::client — the C++ client library of framegraphd (client/include/framegraph/client/client.h).
# Its public headers speak core types only, so transport (and Cyclone) stay PRIVATE; src/ holds the
# internal headers (call engine, executor, ClientAccess), which are not installed.
add_library(framegraph_client STATIC src/client.cc src/call_engine.cc src/executor.cc src/pose_subscription.cc
                                     src/broadcaster.cc src/transform_subscription.cc src/shm_reader.cc)
add_library(framegraph::client ALIAS framegraph_client)
target_include_directories(framegraph_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(framegraph_client PUBLIC framegraph::core PRIVATE framegraph::transport)
framegraph_set_warnings(framegraph_client)

add_executable(framegraph-example-minimal examples/minimal.cc)
target_link_libraries(framegraph-example-minimal PRIVATE framegraph::client)
framegraph_set_warnings(framegraph-example-minimal)

# framegraph::json — the JSON-lines codec of `framegraph batch` (request parsing, reply
# formatting). Used by the CLI for `batch --local` and for the remote batch.
add_library(framegraph_json STATIC src/json_codec.cc)
add_library(framegraph::json ALIAS framegraph_json)
target_include_directories(framegraph_json PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# nlohmann stays PRIVATE: the codec's header speaks core types and strings only.
target_link_libraries(framegraph_json PUBLIC framegraph::core PRIVATE nlohmann_json::nlohmann_json)
framegraph_set_warnings(framegraph_json)

# The framegraph CLI: main.cc wires CLI11 subcommands; each subcommand lives in its own
# <name>_command.{h,cc} in cli/ (globbed), so new subcommands add files, not conflicts.
# `batch --local` and `convert` use the core and the codec only; the service subcommands use
# framegraph::client; record, replay and --mcap use framegraph::recording.
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cc)
add_executable(framegraph ${cli_sources})
target_link_libraries(framegraph PRIVATE framegraph::client framegraph::core framegraph::json framegraph::recording
                                         framegraph::transport
                                         CLI11::CLI11 nlohmann_json::nlohmann_json)
framegraph_set_warnings(framegraph)
