# The `derivlab` tool: flag parsing and printing; every cli_*.cpp is one subcommand group that
# registers itself, and the work is a library call.
file(GLOB derivlab_cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli_*.cpp)
add_executable(derivlab main.cpp ${derivlab_cli_sources})
target_include_directories(derivlab PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(derivlab PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json
                      derivlab::estimator derivlab::analysis derivlab::chen derivlab::plot
                      derivlab::pendulum derivlab::process derivlab::lab derivlab::msg derivlab::text
                      derivlab::version)
