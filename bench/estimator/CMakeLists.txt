# Speed of the estimator (Google Benchmark; a benchmark, never a test) and the streaming
# estimator's accuracy against the direct FIR over long runs.
add_executable(derivlab_bench bench_estimator.cpp)
target_link_libraries(derivlab_bench PRIVATE derivlab::estimator benchmark::benchmark
                      benchmark::benchmark_main)
add_executable(derivlab_stream_accuracy stream_accuracy.cpp)
target_link_libraries(derivlab_stream_accuracy PRIVATE derivlab::estimator CLI11::CLI11)
# The instruction counter's driver (bench/estimator/callgrind.sh).
add_executable(derivlab_kernel_count kernel_count.cpp)
target_link_libraries(derivlab_kernel_count PRIVATE derivlab::estimator)
