# The floor of the lab's estimator hop: the lab's types and QoS, three processes, no service
# work (run by latency.sh; a benchmark tool, never a test).
add_executable(derivlab_dds_relay relay.cpp)
target_link_libraries(derivlab_dds_relay PRIVATE derivlab::dds derivlab::msg derivlab::process CLI11::CLI11)
# A large recording for the replay benchmark (replay.sh).
if(TARGET derivlab_mcap)
  add_executable(derivlab_replay_bench_file replay_file.cpp)
  target_link_libraries(derivlab_replay_bench_file PRIVATE derivlab::mcap)
endif()
# glibc's heap figures of a running service, preloaded by soak.sh.
add_library(derivlab_mallstat MODULE mallstat.c)
target_link_libraries(derivlab_mallstat PRIVATE Threads::Threads)
