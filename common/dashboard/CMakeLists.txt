# derivlab::dashboard: the live dashboard that derivlab-monitor serves (cpp-httplib, Debian's
# libcpp-httplib-dev): the decimated live signals, the POST body of a variant
# change, the HTTP server with its Server-Sent Events; and the page (web/) with uPlot, pinned by
# web/package-lock.json and installed by `npm ci` into the build tree, then copied with the
# page's own files into share/derivlab/dashboard beside bin/, where the monitor finds them.
# Debian builds it as a shared library (libcpp-httplib.so), with the flags in its pkg-config file.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB IMPORTED_TARGET cpp-httplib)
if(NOT HTTPLIB_FOUND)
  message(FATAL_ERROR "cpp-httplib not found: install Debian's libcpp-httplib-dev (./run.sh deps)")
endif()
find_package(Threads REQUIRED)

add_library(derivlab_dashboard STATIC src/live_series.cpp src/variant_json.cpp src/server.cpp)
target_include_directories(derivlab_dashboard PUBLIC include)
# httplib is public for the tests, which talk to the server with its client.
target_link_libraries(derivlab_dashboard PUBLIC nlohmann_json::nlohmann_json derivlab::lab PkgConfig::HTTPLIB
                      PRIVATE Threads::Threads)
add_library(derivlab::dashboard ALIAS derivlab_dashboard)

find_program(DERIVLAB_NPM npm)
if(NOT DERIVLAB_NPM)
  # The container image builds the services without Node.js: its monitor serves the dashboard's
  # API but not the page.
  message(WARNING "npm not found: the dashboard page (uPlot, installed with `npm ci`) is not "
                  "built; ./run.sh deps installs Debian's npm")
  add_custom_target(derivlab_dashboard_www)
  return()
endif()
set(npm_dir ${CMAKE_CURRENT_BINARY_DIR}/npm)
set(uplot_dist ${npm_dir}/node_modules/uplot/dist)
file(MAKE_DIRECTORY ${npm_dir})
add_custom_command(
  OUTPUT ${uplot_dist}/uPlot.iife.min.js ${uplot_dist}/uPlot.min.css
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/web/package.json
          ${CMAKE_CURRENT_SOURCE_DIR}/web/package-lock.json ${npm_dir}
  COMMAND ${DERIVLAB_NPM} ci --no-audit --no-fund --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${uplot_dist}/uPlot.iife.min.js ${uplot_dist}/uPlot.min.css
  WORKING_DIRECTORY ${npm_dir}
  DEPENDS web/package.json web/package-lock.json
  COMMENT "npm ci: uPlot for the dashboard page"
  VERBATIM)
set(DERIVLAB_DASHBOARD_WWW ${CMAKE_BINARY_DIR}/share/derivlab/dashboard CACHE INTERNAL "")
set(page_files index.html app.js style.css)
set(www_outputs)
foreach(f IN LISTS page_files)
  add_custom_command(OUTPUT ${DERIVLAB_DASHBOARD_WWW}/${f}
                     COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/web/${f} ${DERIVLAB_DASHBOARD_WWW}/${f}
                     DEPENDS web/${f} VERBATIM)
  list(APPEND www_outputs ${DERIVLAB_DASHBOARD_WWW}/${f})
endforeach()
foreach(f IN ITEMS uPlot.iife.min.js uPlot.min.css)
  add_custom_command(OUTPUT ${DERIVLAB_DASHBOARD_WWW}/${f}
                     COMMAND ${CMAKE_COMMAND} -E copy ${uplot_dist}/${f} ${DERIVLAB_DASHBOARD_WWW}/${f}
                     DEPENDS ${uplot_dist}/${f} VERBATIM)
  list(APPEND www_outputs ${DERIVLAB_DASHBOARD_WWW}/${f})
endforeach()
add_custom_target(derivlab_dashboard_www ALL DEPENDS ${www_outputs})
