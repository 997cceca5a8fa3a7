# derivlab::replay: a recording (derivlab::mcap) written back onto DDS, byte for byte, with its
# recorded timing (`derivlab replay`). Needs the MCAP library (zstd) and the lab's DDS types.
if(NOT TARGET derivlab_mcap)
  return()
endif()
add_library(derivlab_replay STATIC src/replay.cpp)
target_include_directories(derivlab_replay PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(derivlab_replay PUBLIC derivlab::mcap PRIVATE derivlab::msg)
set_target_properties(derivlab_replay PROPERTIES EXPORT_NAME replay)
add_library(derivlab::replay ALIAS derivlab_replay)
