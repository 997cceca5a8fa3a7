# The installed package as a user's project sees it: each test installs this build into its own
# scratch prefix and builds tests/package/consumer against it, with find_package or pkg-config;
# the estimator component must not look for the lab's packages.
foreach(mode IN ITEMS cmake pkgconfig)
  add_test(NAME derivlab_package_${mode}_consumer
           COMMAND ${CMAKE_COMMAND} -DDERIVLAB_BUILD=${PROJECT_BINARY_DIR}
                   -DCONSUMER=${CMAKE_CURRENT_SOURCE_DIR}/consumer
                   -DWORK=${CMAKE_CURRENT_BINARY_DIR}/${mode}
                   -DMODE=${mode} -DCXX=${CMAKE_CXX_COMPILER} -DVERSION=${PROJECT_VERSION}
                   -DLIBS=derivlab_estimator -DNEEDED=derivlab_estimator
                   "-DFORBID=CycloneDDS;Protobuf;spdlog"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer_test.cmake)
  set_tests_properties(derivlab_package_${mode}_consumer PROPERTIES LABELS package TIMEOUT 300)
endforeach()
# The lab's components (dds, msg) of a lab build, with find_package; the consumer opens no DDS
# traffic (the loopback profile is set anyway).
if(DERIVLAB_LAB)
  add_test(NAME derivlab_package_lab_consumer
           COMMAND ${CMAKE_COMMAND} -DDERIVLAB_BUILD=${PROJECT_BINARY_DIR}
                   -DCONSUMER=${CMAKE_CURRENT_SOURCE_DIR}/lab_consumer
                   -DWORK=${CMAKE_CURRENT_BINARY_DIR}/lab -DMODE=cmake
                   -DCXX=${CMAKE_CXX_COMPILER} -DVERSION=${PROJECT_VERSION}
                   "-DLIBS=derivlab_dds;derivlab_process;derivlab_msg_types;derivlab_msg_validate"
                   "-DNEEDED=derivlab_dds;derivlab_msg_validate"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer_test.cmake)
  set_tests_properties(derivlab_package_lab_consumer PROPERTIES LABELS package TIMEOUT 300
                       ENVIRONMENT "CYCLONEDDS_URI=${DERIVLAB_DDS_URI}")
endif()

# The estimator without the lab: a second build in this build tree with -DDERIVLAB_LAB=OFF,
# where Cyclone DDS, protobuf and spdlog cannot be found, built and tested (no_lab_build.cmake).
# Only from a lab build: the second build does not start a third.
if(DERIVLAB_LAB)
  set(derivlab_no_lab_launcher)
  if(CMAKE_CXX_COMPILER_LAUNCHER)
    set(derivlab_no_lab_launcher -DLAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER})
  endif()
  add_test(NAME derivlab_package_no_lab_build
           COMMAND ${CMAKE_COMMAND} -DSOURCE=${PROJECT_SOURCE_DIR}
                   -DWORK=${CMAKE_CURRENT_BINARY_DIR}/no-lab -DCXX=${CMAKE_CXX_COMPILER}
                   -DCC=${CMAKE_C_COMPILER} ${derivlab_no_lab_launcher} -DJOBS=1
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/no_lab_build.cmake)
  # A build from nothing took 22 min at -j1 beside another build on the loaded 2-core machine.
  # One compiler at a time (-DJOBS=1) takes one of ctest's slots like any other test, so the
  # suite goes on beside it (RUN_SERIAL with two compilers held the whole machine); COST starts
  # it early, as one of the longest tests.
  set_tests_properties(derivlab_package_no_lab_build PROPERTIES LABELS package TIMEOUT 3600 COST 5000
                       ENVIRONMENT "CYCLONEDDS_URI=${DERIVLAB_DDS_URI}")
endif()
