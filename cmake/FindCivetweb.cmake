# Finds Debian's libcivetweb-dev and defines the imported target Civetweb::civetweb.
#
# Why not find_package(civetweb CONFIG): the package's CMake config (civetweb-targets.cmake) also
# exports civetweb::server, the standalone /usr/bin/civetweb of a package framegraph does not
# install, and CMake refuses the whole config when that file is missing. libcivetweb-dev ships no
# pkg-config file either, so the header and the library are found directly.
find_path(Civetweb_INCLUDE_DIR NAMES civetweb.h)
find_library(Civetweb_LIBRARY NAMES civetweb)
if(Civetweb_INCLUDE_DIR AND EXISTS "${Civetweb_INCLUDE_DIR}/civetweb.h")
  file(STRINGS "${Civetweb_INCLUDE_DIR}/civetweb.h" _civetweb_version_line REGEX "^#define CIVETWEB_VERSION \"")
  string(REGEX REPLACE ".*\"([0-9.]+)\".*" "\\1" Civetweb_VERSION "${_civetweb_version_line}")
  unset(_civetweb_version_line)
endif()
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(Civetweb
  REQUIRED_VARS Civetweb_LIBRARY Civetweb_INCLUDE_DIR
  VERSION_VAR Civetweb_VERSION
  REASON_FAILURE_MESSAGE "install libcivetweb-dev (scripts/setup.sh)")
if(Civetweb_FOUND AND NOT TARGET Civetweb::civetweb)
  add_library(Civetweb::civetweb UNKNOWN IMPORTED)
  set_target_properties(Civetweb::civetweb PROPERTIES
    IMPORTED_LOCATION "${Civetweb_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${Civetweb_INCLUDE_DIR}"
    INTERFACE_COMPILE_DEFINITIONS CIVETWEB_DLL_IMPORTS)
  find_package(Threads REQUIRED)
  target_link_libraries(Civetweb::civetweb INTERFACE Threads::Threads ${CMAKE_DL_LIBS})
endif()
mark_as_advanced(Civetweb_INCLUDE_DIR Civetweb_LIBRARY)
