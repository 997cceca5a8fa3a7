# derivlab's interface definitions: DDS types (dds/*.idl) and config schemas (config/*.proto).
# Both folders are globbed, so new .idl/.proto files (e.g. the pendulum's) need no edit here.

# --- DDS types: idlc -> C, compiled once into a static library -------------------------------
file(GLOB derivlab_idl_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/dds/*.idl)
idlc_generate(TARGET derivlab_msg_gen FILES ${derivlab_idl_files}
              INCLUDES ${CMAKE_CURRENT_SOURCE_DIR}/dds DEFAULT_EXTENSIBILITY final)
# idlc_generate's INTERFACE library would compile the generated .c into every consumer: wrap it.
get_target_property(derivlab_msg_sources derivlab_msg_gen INTERFACE_SOURCES)
# The topic traits (derivlab::msg, common/msg) put these types to use.
add_library(derivlab_msg_types STATIC ${derivlab_msg_sources})
add_dependencies(derivlab_msg_types derivlab_msg_gen_generate)
# Installed as derivlab/msg/lab_types.h beside topics.h, which includes it as "lab_types.h".
target_include_directories(derivlab_msg_types PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}>)
target_link_libraries(derivlab_msg_types PUBLIC CycloneDDS::ddsc)
set_target_properties(derivlab_msg_types PROPERTIES POSITION_INDEPENDENT_CODE ON
                      EXPORT_NAME msg_types)
add_library(derivlab::msg_types ALIAS derivlab_msg_types)

# --- Config schemas: protoc -> C++ ------------------------------------------------------------
file(GLOB derivlab_proto_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/config/*.proto)
add_library(derivlab_config_proto STATIC)
target_sources(derivlab_config_proto PRIVATE ${derivlab_proto_files})
# APPEND_PATH: protoc searches config/ itself, so files import each other by bare name
# (import "plant_pendulum.proto") and the headers land flat in build/idl/config.
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/config)
protobuf_generate(TARGET derivlab_config_proto LANGUAGE cpp APPEND_PATH
                  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR}/config)
target_include_directories(derivlab_config_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/config)
target_link_libraries(derivlab_config_proto PUBLIC protobuf::libprotobuf)
# Generated code is not ours to keep warning-free.
target_compile_options(derivlab_config_proto PRIVATE -w)
add_library(derivlab::config_proto ALIAS derivlab_config_proto)
