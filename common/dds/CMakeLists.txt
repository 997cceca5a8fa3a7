# derivlab's C++ RAII layer over the Cyclone DDS C API (no generated types in here).
add_library(derivlab_dds STATIC src/entity.cpp src/qos.cpp src/security_files.cpp src/status.cpp
            src/waitset.cpp)
target_include_directories(derivlab_dds PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(derivlab_dds PUBLIC CycloneDDS::ddsc PRIVATE derivlab::process)
# Installed as the package component derivlab::dds (cmake/package.cmake).
set_target_properties(derivlab_dds PROPERTIES EXPORT_NAME dds)
add_library(derivlab::dds ALIAS derivlab_dds)
