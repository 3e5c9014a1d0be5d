cmake_minimum_required(VERSION 3.25)
project(framegraph VERSION 0.1.0 LANGUAGES C CXX)

option(FRAMEGRAPH_BUILD_TESTS "Build unit and integration tests" ON)
option(FRAMEGRAPH_BUILD_BENCHMARKS "Build framegraph-bench" ON)
# -Werror is for the project's own checks (scripts/build.sh, hence CI and the README's commands,
# turn it on), not for someone who builds the project: a new compiler's new warning must not break
# their build. The code is kept warning-free on g++ 12 and clang 14 in every build type anyway.
option(FRAMEGRAPH_WERROR "Treat warnings in project code as errors" OFF)
# The Python module `framegraph` (python/): built when pybind11 (Debian pybind11-dev) is found.
option(FRAMEGRAPH_BUILD_PYTHON "Build the Python module framegraph when pybind11 is found" ON)
option(FRAMEGRAPH_BUILD_FUZZERS "Build the libFuzzer targets in fuzz/ (clang only: see scripts/fuzz.sh)" OFF)
set(FRAMEGRAPH_SANITIZE "" CACHE STRING "Sanitizers to enable, e.g. address,undefined or thread")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

include(cmake/FramegraphWarnings.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(CycloneDDS REQUIRED)
find_package(Protobuf REQUIRED)
find_package(spdlog REQUIRED)
# framegraphd's HTTP endpoint (Debian's libcivetweb-dev; cmake/FindCivetweb.cmake says why a module).
list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
find_package(Civetweb 1.15 REQUIRED MODULE)

add_subdirectory(core)
add_subdirectory(recording)
add_subdirectory(idl)
add_subdirectory(transport)
add_subdirectory(proto)
add_subdirectory(server)
add_subdirectory(client)

if(FRAMEGRAPH_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

if(FRAMEGRAPH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# After tests/: its pytest entry needs enable_testing() and the framegraphd target.
# (A tree without python/, as the container's build stage copies, builds without it.)
if(FRAMEGRAPH_BUILD_PYTHON AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/python/CMakeLists.txt)
  add_subdirectory(python)
endif()
