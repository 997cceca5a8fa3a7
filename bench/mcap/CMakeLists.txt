# Speed of the MCAP writer and reader (Google Benchmark; a benchmark, never a test): messages
# per second for 100-byte CDR samples, and the file bytes each message costs.
if(NOT TARGET derivlab_mcap)
  return()
endif()
add_executable(derivlab_mcap_bench bench_mcap.cpp)
target_link_libraries(derivlab_mcap_bench PRIVATE derivlab::mcap benchmark::benchmark
                      benchmark::benchmark_main)
