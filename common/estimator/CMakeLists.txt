# The least-squares derivative estimator (designs, streaming and batch estimation) and the
# variant bank a service hosts. Plain C++ with Eigen: no DDS, no protobuf.
add_library(derivlab_estimator STATIC src/design.cpp src/design_error.cpp src/refusal.cpp
            src/streaming.cpp src/variant_bank.cpp)
target_include_directories(derivlab_estimator PUBLIC include)
target_link_libraries(derivlab_estimator PUBLIC Eigen3::Eigen PRIVATE derivlab::text)
add_library(derivlab::estimator ALIAS derivlab_estimator)
