# The `derivlab` tool: flag parsing and printing; every cli_*.cpp is one subcommand group that
# registers itself, and the work is a library call. Without the lab (DERIVLAB_LAB OFF) it has
# no `lab` and `scenario` subcommands; without zstd no `inspect`.
file(GLOB derivlab_cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli_*.cpp)
if(NOT DERIVLAB_LAB)
  list(FILTER derivlab_cli_sources EXCLUDE REGEX "/cli_(lab|scenario)[a-z_]*\\.cpp$")
endif()
if(NOT TARGET derivlab_mcap)
  list(FILTER derivlab_cli_sources EXCLUDE REGEX "/cli_inspect\\.cpp$")  # no zstd: no MCAP
endif()
if(NOT TARGET derivlab_replay)
  list(FILTER derivlab_cli_sources EXCLUDE REGEX "/cli_replay\\.cpp$")  # no lab or no MCAP
endif()
add_executable(derivlab main.cpp ${derivlab_cli_sources})
target_include_directories(derivlab PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(derivlab PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json
                      derivlab::estimator derivlab::analysis derivlab::chen derivlab::plot
                      derivlab::pendulum derivlab::process derivlab::text derivlab::version)
if(TARGET derivlab_mcap)
  target_link_libraries(derivlab PRIVATE derivlab::mcap)
endif()
if(DERIVLAB_LAB)
  target_link_libraries(derivlab PRIVATE derivlab::lab derivlab::msg derivlab::security)
endif()
if(TARGET derivlab_mcap)
  target_compile_definitions(derivlab PRIVATE DERIVLAB_HAVE_MCAP=1)  # estimate reads recordings
endif()
if(TARGET derivlab_replay)
  target_link_libraries(derivlab PRIVATE derivlab::replay derivlab::process)
endif()
