# framegraph::transport — RAII over the Cyclone C API, QoS, the request/reply channel and the one
# place that maps wire structs to core types.
file(GLOB transport_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(framegraph_transport STATIC ${transport_sources})
add_library(framegraph::transport ALIAS framegraph_transport)
target_include_directories(framegraph_transport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# spdlog is PUBLIC: SetLogger's signature names spdlog::logger. OpenSSL's libcrypto (libssl-dev)
# hashes subject names for the server's authorization (authenticated_subject.h).
find_package(OpenSSL REQUIRED)
target_link_libraries(framegraph_transport PUBLIC framegraph::core framegraph::idl spdlog::spdlog Threads::Threads
                                           PRIVATE OpenSSL::Crypto)
framegraph_set_warnings(framegraph_transport)
