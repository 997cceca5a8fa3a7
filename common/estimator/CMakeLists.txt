add_library(derivlab_estimator STATIC src/design.cpp src/streaming.cpp)
target_include_directories(derivlab_estimator PUBLIC include)
target_link_libraries(derivlab_estimator PUBLIC Eigen3::Eigen)
add_library(derivlab::estimator ALIAS derivlab_estimator)
