# The `derivlab` tool. Every cli_*.cpp is one subcommand group that registers itself.
file(GLOB derivlab_cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli_*.cpp)
add_executable(derivlab main.cpp ${derivlab_cli_sources})
target_include_directories(derivlab PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(derivlab PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json
                      derivlab::estimator derivlab::plot)
# Further libraries a subcommand needs are added here by its owner.
include(${CMAKE_CURRENT_SOURCE_DIR}/cli_libs.cmake OPTIONAL)
