# The lab's DDS types (generated from idl/dds by idlc) with their topic traits: the topic name
# and type descriptor of each message type, so a dds::Writer<T>/Reader<T> needs no more.
add_library(derivlab_msg INTERFACE)
target_include_directories(derivlab_msg INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(derivlab_msg INTERFACE derivlab::msg_types derivlab::dds)
# Installed with derivlab::msg_types and derivlab::msg_validate as the package component
# derivlab::msg (cmake/package.cmake).
set_target_properties(derivlab_msg PROPERTIES EXPORT_NAME msg)
add_library(derivlab::msg ALIAS derivlab_msg)

# derivlab/msg/validate.h: the one check of each message type a service runs before using a sample.
add_library(derivlab_msg_validate STATIC src/validate.cpp)
target_include_directories(derivlab_msg_validate PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(derivlab_msg_validate PUBLIC derivlab::msg)
set_target_properties(derivlab_msg_validate PROPERTIES EXPORT_NAME msg_validate)
add_library(derivlab::msg_validate ALIAS derivlab_msg_validate)
