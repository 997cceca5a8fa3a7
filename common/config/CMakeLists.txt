# Loading protobuf text-format config files, with errors that name the file, field and value.
add_library(derivlab_config STATIC src/textproto.cpp)
target_include_directories(derivlab_config PUBLIC include)
target_link_libraries(derivlab_config PUBLIC protobuf::libprotobuf)
add_library(derivlab::config ALIAS derivlab_config)
