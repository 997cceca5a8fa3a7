# Child processes started, watched and stopped by their own pid, and the environment they and
# every derivlab tool share (DDS domain, loopback Cyclone DDS profile). Plain POSIX: no DDS.
add_library(derivlab_process STATIC src/spec.cpp src/child.cpp src/environment.cpp)
target_include_directories(derivlab_process PUBLIC include)
# The loopback profile this build was configured with: the fallback when no checkout holds
# deploy/cyclonedds/loopback.xml above the running executable.
target_compile_definitions(derivlab_process PRIVATE DERIVLAB_DEFAULT_DDS_URI="${DERIVLAB_DDS_URI}")
add_library(derivlab::process ALIAS derivlab_process)
