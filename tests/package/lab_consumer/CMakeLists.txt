# A project outside derivlab that uses the lab's components of the installed package.
cmake_minimum_required(VERSION 3.25)
project(derivlab_lab_consumer LANGUAGES C CXX)
find_package(derivlab 0.2 REQUIRED COMPONENTS dds msg)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE derivlab::dds derivlab::msg derivlab::msg_validate)
# The same program on the shared libraries (their SONAMEs are checked by consumer_test.cmake).
add_executable(consumer_shared main.cpp)
target_link_libraries(consumer_shared PRIVATE derivlab::dds_shared derivlab::msg_shared
                      derivlab::msg_validate_shared)
