# derivlab: least-squares derivative estimation and a distributed lab to compare estimators.
cmake_minimum_required(VERSION 3.25)
project(derivlab VERSION 0.2.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# Every executable (the CLI, the services, the tests, the benchmarks) lands in build/bin.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(DERIVLAB_BUILD_TESTS "Build the GoogleTest suites" ON)
option(DERIVLAB_BUILD_BENCH "Build the Google Benchmark targets" ON)

add_compile_options(-Wall -Wextra -Wpedantic)

# The loopback Cyclone DDS profile every process and test started on these machines must use.
set(DERIVLAB_DDS_LOOPBACK_PROFILE ${PROJECT_SOURCE_DIR}/deploy/cyclonedds/loopback.xml)
set(DERIVLAB_DDS_URI "file://${DERIVLAB_DDS_LOOPBACK_PROFILE}")

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(CLI11 CONFIG QUIET)
if(NOT CLI11_FOUND)
  # Debian 12's libcli11-dev ships the headers; its CMake config is not always installed.
  add_library(CLI11::CLI11 INTERFACE IMPORTED)
endif()
find_package(nlohmann_json 3 REQUIRED)
# OFF: the estimator and its libraries, their tests, the Python module and `derivlab design|
# estimate|chen|montecarlo` only, without Cyclone DDS, protobuf and spdlog (cmake/derivlab.cmake
# lists the folders of the lab; the test derivlab_package_no_lab_build proves it).
option(DERIVLAB_LAB "Build the distributed lab (needs Cyclone DDS, protobuf and spdlog)" ON)
if(DERIVLAB_LAB)
  find_package(CycloneDDS REQUIRED)
  find_package(Protobuf REQUIRED)
  find_package(spdlog REQUIRED)  # the services' logs (common/service)
  find_package(prometheus-cpp CONFIG REQUIRED)  # the services' /metrics (common/service)
endif()

if(DERIVLAB_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

include(cmake/derivlab.cmake)

# Each component is its own folder with its own CMakeLists.txt, so components can grow apart.
derivlab_add_subdirectories(idl)
derivlab_add_subdirectories(common)
derivlab_add_subdirectories(services)
derivlab_add_subdirectories(python)
if(DERIVLAB_BUILD_TESTS)
  derivlab_add_subdirectories(tests)
endif()
if(DERIVLAB_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  derivlab_add_subdirectories(bench)
endif()

# The installable C++ package (cmake --install): config files, components, derivlab.pc.
include(cmake/package.cmake)
