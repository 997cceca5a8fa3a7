# derivlab-estimator. The variant bank (estimators, sequence checks, predictions) is a plain
# library without DDS; the node wires it to DDS.
add_library(derivlab_variant_bank STATIC variant_bank.cpp)
target_include_directories(derivlab_variant_bank PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(derivlab_variant_bank PUBLIC derivlab::estimator)

add_executable(derivlab-estimator main.cpp estimator_node.cpp)
target_link_libraries(derivlab-estimator PRIVATE derivlab_variant_bank derivlab::service
                      derivlab::config_proto)
