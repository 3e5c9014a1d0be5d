# The Python module `framegraph` (docs/python.md): a pybind11 extension (framegraph._framegraph)
# plus the pure-Python package around it. The build tree's python/ directory is importable as it is:
#   PYTHONPATH=build/python /usr/bin/python3 -c 'import framegraph'
# `cmake --install` puts the package into Debian's python3 dist-packages.
#
# Debian's interpreter (/usr/bin/python3, whose numpy, scipy and pytest come from Debian packages,
# scripts/setup.sh) is preferred over whatever `python3` is first on PATH (e.g. a pyenv build
# without numpy); pass -DPython_EXECUTABLE=... to choose another.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3.9 COMPONENTS Interpreter Development.Module QUIET)
if(Python_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT Python_FOUND OR NOT pybind11_FOUND)
  message(STATUS "framegraph: the Python module is not built (needs pybind11-dev and python3-dev: scripts/setup.sh)")
  return()
endif()
message(STATUS "framegraph: building the Python module for ${Python_EXECUTABLE} (${Python_VERSION})")

# A shared module can only link position-independent code: build the static libraries it uses
# with -fPIC (on x86-64 this costs the executables nothing measurable; they are PIE anyway).
set_target_properties(framegraph_core framegraph_json framegraph_client framegraph_transport framegraph_idl
                      PROPERTIES POSITION_INDEPENDENT_CODE ON)

set(FRAMEGRAPH_PYTHON_DIR ${CMAKE_CURRENT_BINARY_DIR}/framegraph)
pybind11_add_module(framegraph_python MODULE src/module.cc src/local.cc src/client.cc src/arrays.cc)
set_target_properties(framegraph_python PROPERTIES
  OUTPUT_NAME _framegraph
  LIBRARY_OUTPUT_DIRECTORY ${FRAMEGRAPH_PYTHON_DIR})
target_link_libraries(framegraph_python PRIVATE framegraph::client framegraph::json framegraph::core)
framegraph_set_warnings(framegraph_python)
# g++ 12 reports -Wnull-dereference inside libstdc++'s vector and hashtable as inlined into
# pybind11's own headers (its type registry), not in this code; everything else stays on.
target_compile_options(framegraph_python PRIVATE -Wno-null-dereference)

# The pure-Python part, copied beside the extension so the build tree is a complete package.
set(framegraph_python_files __init__.py __init__.pyi py.typed)
foreach(file IN LISTS framegraph_python_files)
  configure_file(framegraph/${file} ${FRAMEGRAPH_PYTHON_DIR}/${file} COPYONLY)
endforeach()

# Debian's python3 reads /usr/lib/python3/dist-packages (its own packages) and, for a local
# prefix, /usr/local/lib/python3.X/dist-packages.
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(default_python_install_dir lib/python3/dist-packages)
else()
  set(default_python_install_dir lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages)
endif()
set(FRAMEGRAPH_PYTHON_INSTALL_DIR ${default_python_install_dir} CACHE STRING
    "Where `cmake --install` puts the Python package framegraph (relative to the prefix)")
install(TARGETS framegraph_python LIBRARY DESTINATION ${FRAMEGRAPH_PYTHON_INSTALL_DIR}/framegraph COMPONENT python)
list(TRANSFORM framegraph_python_files PREPEND ${FRAMEGRAPH_PYTHON_DIR}/)
install(FILES ${framegraph_python_files} DESTINATION ${FRAMEGRAPH_PYTHON_INSTALL_DIR}/framegraph COMPONENT python)

if(FRAMEGRAPH_BUILD_TESTS)
  # pytest, on a DDS domain claimed for the run (the Client tests start their own framegraphd).
  add_test(NAME python_pytest
           COMMAND ${PROJECT_SOURCE_DIR}/tests/testing/with_test_domain.sh
                   ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_pytest PROPERTIES
    LABELS python
    TIMEOUT 180
    ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};FRAMEGRAPH_BIN=${PROJECT_BINARY_DIR}/bin;PYTHONDONTWRITEBYTECODE=1")
endif()
