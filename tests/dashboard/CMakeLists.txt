# The live dashboard as a person uses it: Debian's chromium, driven by playwright-core (pinned
# by package-lock.json, installed with `npm ci` into the build tree), opens the page a Chen A/B
# lab's monitor serves, reads its plots and table, changes a variant from the page, and saves a
# screenshot into the test's work folder. Needs node, npm, the npm registry and chromium; fails
# with a clear message without them.
if(NOT TARGET derivlab OR NOT TARGET derivlab-monitor)
  return()
endif()
add_test(NAME derivlab_dashboard_browser
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_test.sh ${CMAKE_CURRENT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/node ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/work)
# SERIAL: a 1 kHz lab of four processes and a browser are load enough for a 2-core machine.
set_tests_properties(derivlab_dashboard_browser PROPERTIES
  LABELS "node;dds;dashboard" TIMEOUT 600 RUN_SERIAL TRUE
  ENVIRONMENT "CYCLONEDDS_URI=${DERIVLAB_DDS_URI};DERIVLAB_DOMAIN=140")

# The page's parts without a browser or DDS: the decimated series, the POST body, the server's
# token check and answers.
derivlab_gtest(derivlab_dashboard_test SOURCES dashboard_test.cpp
               LIBS derivlab::dashboard LABELS dashboard TIMEOUT 60)
find_package(Threads REQUIRED)
target_link_libraries(derivlab_dashboard_test PRIVATE Threads::Threads)
