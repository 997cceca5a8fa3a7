target_link_libraries(derivlab PRIVATE derivlab::analysis derivlab::chen)  # cli engineer: design/estimate/chen/montecarlo
target_link_libraries(derivlab PRIVATE derivlab::lab)  # derivlab lab up|set-variant|add-variant|remove-variant
target_link_libraries(derivlab PRIVATE derivlab::process)  # DDS domain and loopback profile of every subcommand
target_link_libraries(derivlab PRIVATE derivlab::pendulum)  # pendulum engineer: derivlab scenario
target_link_libraries(derivlab PRIVATE derivlab::msg)  # pendulum engineer: derivlab scenario --distributed
