# How derivlab writes a number into a message, an error or a progress line: one helper for all.
add_library(derivlab_text INTERFACE)
target_include_directories(derivlab_text INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
set_target_properties(derivlab_text PROPERTIES EXPORT_NAME text)
add_library(derivlab::text ALIAS derivlab_text)
