# A project outside derivlab that uses the installed package, as a user's project would.
cmake_minimum_required(VERSION 3.25)
project(derivlab_consumer LANGUAGES CXX)
find_package(derivlab 0.2 REQUIRED COMPONENTS estimator)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE derivlab::estimator derivlab::version)
# The same program on the shared library (its SONAME is checked by consumer_test.cmake).
add_executable(consumer_shared main.cpp)
target_link_libraries(consumer_shared PRIVATE derivlab::estimator_shared derivlab::version)
