# Chen's chaotic oscillator (paper eq. (35)-(36)): an accurate simulation with analytic true
# derivatives of x1, the reference signal of the paper's Fig. 1 and 2. Header-only Boost.Odeint.
add_library(derivlab_chen STATIC src/chen.cpp)
target_include_directories(derivlab_chen PUBLIC include)
add_library(derivlab::chen ALIAS derivlab_chen)
