# cmake -DSOURCE=<derivlab source> -DWORK=<build folder> -DCXX=<compiler> -DCC=<compiler>
#       [-DLAUNCHER=<ccache>] [-DJOBS=N] -P no_lab_build.cmake
# Configures and builds derivlab with -DDERIVLAB_LAB=OFF in WORK while CMake may not find Cyclone
# DDS, protobuf or spdlog (what only the lab needs), then runs that build's tests and
# `derivlab --version`: the estimator, its tests, the Python module and `derivlab design|
# estimate|montecarlo` need none of them.
foreach(var SOURCE WORK CXX CC)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "no_lab_build.cmake: -D${var}= is missing")
  endif()
endforeach()
if(NOT JOBS)
  set(JOBS 2)
endif()

function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${ARGN}\n${out}\n${err}")
  endif()
  message(STATUS "${what}: ok")
  set(out "${out}" PARENT_SCOPE)
endfunction()

set(lab_packages CycloneDDS Protobuf spdlog)
set(disable)
foreach(p IN LISTS lab_packages)
  list(APPEND disable -DCMAKE_DISABLE_FIND_PACKAGE_${p}=TRUE)
endforeach()
set(launchers)
if(LAUNCHER)
  set(launchers -DCMAKE_CXX_COMPILER_LAUNCHER=${LAUNCHER} -DCMAKE_C_COMPILER_LAUNCHER=${LAUNCHER})
endif()
# The benchmarks are left out for time only: none of them needs the lab.
run("configure with -DDERIVLAB_LAB=OFF, without ${lab_packages}"
    ${CMAKE_COMMAND} -S ${SOURCE} -B ${WORK} -DDERIVLAB_LAB=OFF -DDERIVLAB_BUILD_BENCH=OFF
    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=${CXX} -DCMAKE_C_COMPILER=${CC}
    ${launchers} ${disable})
run("build" ${CMAKE_COMMAND} --build ${WORK} -j ${JOBS})
foreach(absent IN ITEMS derivlab-estimator derivlab-plant derivlab-monitor)
  if(EXISTS ${WORK}/bin/${absent})
    message(FATAL_ERROR "the -DDERIVLAB_LAB=OFF build in ${WORK} built the service ${absent}")
  endif()
endforeach()
run("the build's tests" ${CMAKE_CTEST_COMMAND} --test-dir ${WORK} --output-on-failure -j ${JOBS}
    --timeout 300)
string(REGEX MATCH "([0-9]+) tests? failed out of ([0-9]+)" summary "${out}")
message(STATUS "${summary}")
string(REGEX MATCH "tests passed, 0 tests failed out of ([1-9][0-9]*)" passed "${out}")
if(NOT passed)
  message(FATAL_ERROR "the -DDERIVLAB_LAB=OFF build ran no tests:\n${out}")
endif()
message(STATUS "${passed}")
run("derivlab --version" ${WORK}/bin/derivlab --version)
if(NOT out MATCHES "^derivlab [0-9]+\\.[0-9]+\\.[0-9]+")
  message(FATAL_ERROR "derivlab --version of the -DDERIVLAB_LAB=OFF build printed: ${out}")
endif()
foreach(command IN ITEMS design estimate montecarlo)
  run("derivlab ${command} --help" ${WORK}/bin/derivlab ${command} --help)
endforeach()
