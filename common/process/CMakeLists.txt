# Child processes started, watched and stopped by their own pid, and the environment they and
# every derivlab tool share (DDS domain, loopback Cyclone DDS profile). Plain POSIX: no DDS.
add_library(derivlab_process STATIC src/spec.cpp src/child.cpp src/environment.cpp)
target_include_directories(derivlab_process PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
# The loopback profile this build was configured with: the fallback when no checkout holds
# deploy/cyclonedds/loopback.xml above the running executable.
target_compile_definitions(derivlab_process PRIVATE DERIVLAB_DEFAULT_DDS_URI="${DERIVLAB_DDS_URI}")
set_target_properties(derivlab_process PROPERTIES EXPORT_NAME process)
add_library(derivlab::process ALIAS derivlab_process)
