# Helpers shared by every component's CMakeLists.txt.

# Adds DIR itself when it has a CMakeLists.txt, otherwise every direct child folder that has one.
# -DDERIVLAB_COMPONENTS="common/estimator;tests/estimator" restricts a (developer) build to the
# listed folders, so one component can be built while another is half-written.
set(DERIVLAB_COMPONENTS "" CACHE STRING "Only build these folders (empty: all)")
# The folders of the distributed lab (they need Cyclone DDS or protobuf): left out when
# DERIVLAB_LAB is OFF.
set(DERIVLAB_LAB_FOLDERS
  idl common/config common/dashboard common/dds common/lab common/monitor common/msg common/plant
  common/replay common/security common/service
  services/controller services/diagnosis services/estimator services/health services/monitor
  services/plant services/recorder
  tests/config tests/dashboard tests/dds tests/deploy tests/fuzz tests/lab tests/monitor tests/msg
  tests/netns tests/pendulum tests/plant tests/recorder tests/replay tests/security tests/service
  bench/lab)
function(derivlab_component_enabled path out)
  if(NOT DERIVLAB_LAB AND path IN_LIST DERIVLAB_LAB_FOLDERS)
    set(${out} FALSE PARENT_SCOPE)
  elseif(NOT DERIVLAB_COMPONENTS OR path IN_LIST DERIVLAB_COMPONENTS)
    set(${out} TRUE PARENT_SCOPE)
  else()
    set(${out} FALSE PARENT_SCOPE)
  endif()
endfunction()

function(derivlab_add_subdirectories dir)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    derivlab_component_enabled(${dir} enabled)
    if(enabled)
      add_subdirectory(${dir})
    endif()
    return()
  endif()
  file(GLOB children LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/${dir}
       ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*)
  list(SORT children)
  foreach(child IN LISTS children)
    derivlab_component_enabled(${dir}/${child} enabled)
    if(enabled AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/${child}/CMakeLists.txt)
      add_subdirectory(${dir}/${child})
    endif()
  endforeach()
endfunction()

# derivlab_gtest(NAME SOURCES a.cpp ... LIBS lib ... [LABELS l ...] [TIMEOUT s] [SERIAL])
# One GoogleTest executable; each TEST becomes a ctest test that runs with the loopback
# Cyclone DDS profile (hard rule: no process started here may pick another interface).
function(derivlab_gtest name)
  cmake_parse_arguments(T "SERIAL" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 120)
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    DERIVLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    DERIVLAB_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  set(props ENVIRONMENT "CYCLONEDDS_URI=${DERIVLAB_DDS_URI}" TIMEOUT ${T_TIMEOUT})
  if(T_LABELS)
    list(APPEND props LABELS "${T_LABELS}")
  endif()
  if(T_SERIAL)
    list(APPEND props RUN_SERIAL TRUE)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${props})
endfunction()
