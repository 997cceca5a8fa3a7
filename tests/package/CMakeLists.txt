# The installed package as a user's project sees it: each test installs this build into its own
# scratch prefix and builds tests/package/consumer against it, with find_package or pkg-config.
foreach(mode IN ITEMS cmake pkgconfig)
  add_test(NAME derivlab_package_${mode}_consumer
           COMMAND ${CMAKE_COMMAND} -DDERIVLAB_BUILD=${PROJECT_BINARY_DIR}
                   -DCONSUMER=${CMAKE_CURRENT_SOURCE_DIR}/consumer
                   -DWORK=${CMAKE_CURRENT_BINARY_DIR}/${mode}
                   -DMODE=${mode} -DCXX=${CMAKE_CXX_COMPILER}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer_test.cmake)
  set_tests_properties(derivlab_package_${mode}_consumer PROPERTIES LABELS package TIMEOUT 300)
endforeach()
