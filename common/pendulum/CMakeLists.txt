# The inverted pendulum lab's science (Section V-B): model, trajectory design, diagnosis, LQR and
# an in-process lockstep scenario. Plain C++ with Eigen and Boost.Odeint; no DDS.
add_library(derivlab_pendulum STATIC
  src/model.cpp src/trajectory.cpp src/lqr.cpp src/diagnosis.cpp src/controller.cpp
  src/scenario.cpp src/score.cpp)
target_include_directories(derivlab_pendulum PUBLIC include)
target_link_libraries(derivlab_pendulum PUBLIC Eigen3::Eigen derivlab::estimator)
add_library(derivlab::pendulum ALIAS derivlab_pendulum)
