target_link_libraries(derivlab PRIVATE derivlab::analysis derivlab::chen)  # cli engineer: design/estimate/chen/montecarlo
target_link_libraries(derivlab PRIVATE derivlab::launch)  # lab engineer: derivlab lab up|set-variant|add-variant|remove-variant
target_compile_definitions(derivlab PRIVATE DERIVLAB_DEFAULT_DDS_URI="${DERIVLAB_DDS_URI}")  # lab engineer
target_link_libraries(derivlab PRIVATE derivlab::pendulum)  # pendulum engineer: derivlab scenario
target_link_libraries(derivlab PRIVATE derivlab::msg)  # pendulum engineer: derivlab scenario --distributed
target_link_libraries(derivlab PRIVATE derivlab::lab)
