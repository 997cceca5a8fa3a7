target_link_libraries(derivlab PRIVATE derivlab::analysis derivlab::chen)  # cli engineer: design/estimate/chen/montecarlo
