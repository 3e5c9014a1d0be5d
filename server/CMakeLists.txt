# framegraph::server_lib (service logic, config) and framegraphd (main only wires).
file(GLOB server_lib_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
list(REMOVE_ITEM server_lib_sources ${CMAKE_CURRENT_SOURCE_DIR}/src/main.cc)
add_library(framegraph_server_lib STATIC ${server_lib_sources})
add_library(framegraph::server_lib ALIAS framegraph_server_lib)
target_include_directories(framegraph_server_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
find_package(ZLIB REQUIRED)  # crc32 of the snapshot file
target_link_libraries(framegraph_server_lib PUBLIC framegraph::transport framegraph::proto spdlog::spdlog
                                            PRIVATE ZLIB::ZLIB Civetweb::civetweb nlohmann_json::nlohmann_json)
# /metrics and the status page report it (metrics.cc).
target_compile_definitions(framegraph_server_lib PRIVATE FRAMEGRAPH_VERSION="${PROJECT_VERSION}")
framegraph_set_warnings(framegraph_server_lib)

add_executable(framegraphd src/main.cc)
target_link_libraries(framegraphd PRIVATE framegraph::server_lib CLI11::CLI11)
framegraph_set_warnings(framegraphd)
