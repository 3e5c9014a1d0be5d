# libFuzzer targets (clang only). Built in a build directory of their own by scripts/fuzz.sh,
# which configures with clang, FRAMEGRAPH_BUILD_FUZZERS=ON and
# FRAMEGRAPH_SANITIZE=address,undefined,fuzzer-no-link, so the libraries under test carry coverage
# instrumentation and the sanitizers; the main build (g++) never sees this directory.
#
# A new target: add <name>_fuzzer.cc here with framegraph_add_fuzzer(<name> <libraries>) and its
# seeds in corpus/<name>/; scripts/fuzz.sh runs every target it finds.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "FRAMEGRAPH_BUILD_FUZZERS needs clang (libFuzzer); use scripts/fuzz.sh")
endif()

add_custom_target(framegraph_fuzzers)

function(framegraph_add_fuzzer name)
  set(target framegraph_fuzz_${name})
  add_executable(${target} ${name}_fuzzer.cc)
  target_link_libraries(${target} PRIVATE ${ARGN})
  framegraph_set_warnings(${target})
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  add_dependencies(framegraph_fuzzers ${target})
endfunction()

framegraph_add_fuzzer(mcap_reader framegraph::recording)
# The service's decoders (issue 11 §8): the JSON lines of `framegraph batch`, a Request sample
# through the wire mapping and the dispatcher, TransformBatch and ROS 2 TFMessage samples through
# ingest's mapping, and the server config.
framegraph_add_fuzzer(json_lines framegraph::json framegraph::core)
framegraph_add_fuzzer(request framegraph::server_lib framegraph::transport)
# The in-place readers of lookup requests and their replies (transport/src/wire_view.h), against
# Cyclone's checker and deserialiser.
framegraph_add_fuzzer(wire_view framegraph::transport)
target_include_directories(framegraph_fuzz_wire_view PRIVATE ${PROJECT_SOURCE_DIR}/transport/src)
# The request reader's raw samples (transport/src/raw_sample_type.h): the bytes as a peer sent
# them, header included, checked as Cyclone checks them, then read.
framegraph_add_fuzzer(raw_sample framegraph::transport)
target_include_directories(framegraph_fuzz_raw_sample PRIVATE ${PROJECT_SOURCE_DIR}/transport/src)
framegraph_add_fuzzer(transform_batch framegraph::server_lib framegraph::transport)
framegraph_add_fuzzer(config framegraph::server_lib)
# The shared-memory segment's reader over a mutated copy of a live segment (issue 15).
framegraph_add_fuzzer(segment framegraph::json framegraph::core)

# Writes the seed corpus of mcap_reader (small valid recordings): run it to regenerate
# corpus/mcap_reader/ after a format change.
add_executable(framegraph-make-mcap-seeds make_mcap_seeds.cc)
target_link_libraries(framegraph-make-mcap-seeds PRIVATE framegraph::recording)
framegraph_set_warnings(framegraph-make-mcap-seeds)
