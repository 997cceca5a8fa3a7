# The one derivlab version, from project(VERSION) in the top-level CMakeLists.txt, as a generated
# header: every binary's --version and the installed package report the same number.
configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/derivlab/version.h @ONLY)
add_library(derivlab_version INTERFACE)
target_include_directories(derivlab_version INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include> $<INSTALL_INTERFACE:include>)
set_target_properties(derivlab_version PROPERTIES EXPORT_NAME version)
add_library(derivlab::version ALIAS derivlab_version)
