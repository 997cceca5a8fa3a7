# DDS Security for the lab: roles, governance and permissions documents, openssl signing, the
# Cyclone profile fragment (derivlab security init / sign, lab up --security).
find_path(DERIVLAB_DDS_SECURITY_PLUGIN_DIR libdds_security_auth.so
          PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/libddsc0debian /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}
                /usr/local/lib
          DOC "folder of Cyclone DDS's libdds_security_*.so plugins")
add_library(derivlab_security STATIC src/security.cpp)
target_include_directories(derivlab_security PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(derivlab_security PUBLIC derivlab::dds PRIVATE derivlab::process)
if(DERIVLAB_DDS_SECURITY_PLUGIN_DIR)
  target_compile_definitions(derivlab_security PRIVATE
                             DERIVLAB_DDS_SECURITY_PLUGIN_DIR="${DERIVLAB_DDS_SECURITY_PLUGIN_DIR}")
endif()
add_library(derivlab::security ALIAS derivlab_security)
