# The least-squares derivative estimator (designs, streaming and batch estimation), the other
# differentiator families behind one interface (differentiator.h), and the variant bank a
# service hosts. Plain C++ with Eigen: no DDS, no protobuf. Installed as the package component
# derivlab::estimator (cmake/package.cmake).
add_library(derivlab_estimator STATIC src/design.cpp src/design_error.cpp src/refusal.cpp
            src/streaming.cpp src/uniform_filter.cpp src/shared_window.cpp src/variant_bank.cpp
            src/differentiator.cpp src/differentiator_spec.cpp src/least_squares_differentiator.cpp
            src/jacobi.cpp src/butterworth.cpp src/kalman.cpp src/levant.cpp src/theory.cpp)
target_include_directories(derivlab_estimator PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(derivlab_estimator PUBLIC Eigen3::Eigen PRIVATE derivlab::text)
target_compile_features(derivlab_estimator PUBLIC cxx_std_20)
set_target_properties(derivlab_estimator PROPERTIES EXPORT_NAME estimator
                      POSITION_INDEPENDENT_CODE ON)
add_library(derivlab::estimator ALIAS derivlab_estimator)
# No contraction of a·b + c into one rounding: every path (scalar, SSE2, AVX2) then rounds the
# same operations the same way, which the bit-for-bit equalities of the streaming paths rely on.
target_compile_options(derivlab_estimator PRIVATE -ffp-contract=off -Wno-psabi)
