# How derivlab writes a number into a message, an error or a progress line: one helper for all.
add_library(derivlab_text INTERFACE)
target_include_directories(derivlab_text INTERFACE include)
add_library(derivlab::text ALIAS derivlab_text)
