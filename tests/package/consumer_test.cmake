# cmake -DDERIVLAB_BUILD=<build dir> -DCONSUMER=<consumer source> -DWORK=<scratch dir>
#       -DMODE=cmake|pkgconfig -DCXX=<compiler> -DVERSION=<derivlab version>
#       -DLIBS=<library>;... -DNEEDED=<library>;... [-DFORBID=<package>;...]
#       -P consumer_test.cmake
# Installs the derivlab build into WORK/prefix, then builds the consumer against that prefix
# only, with find_package (MODE cmake) or with pkg-config (MODE pkgconfig), and runs it. Each
# library of LIBS must be installed static and shared with its SONAME; the consumer's
# consumer_shared, where it builds one, must need each library of NEEDED by that SONAME. The
# packages in FORBID may not be found while the consumer is configured (the components it asks
# for must not need them).
foreach(var DERIVLAB_BUILD CONSUMER WORK MODE CXX VERSION LIBS NEEDED)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "consumer_test.cmake: -D${var}= is missing")
  endif()
endforeach()

function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${ARGN}\n${out}\n${err}")
  endif()
  message(STATUS "${what}: ok\n${out}")
  set(out "${out}" PARENT_SCOPE)
endfunction()

file(REMOVE_RECURSE ${WORK})
set(prefix ${WORK}/prefix)
run("cmake --install" ${CMAKE_COMMAND} --install ${DERIVLAB_BUILD} --prefix ${prefix})
file(GLOB_RECURSE pc_files ${prefix}/*/derivlab.pc)
file(GLOB_RECURSE config_files ${prefix}/*/derivlabConfig.cmake ${prefix}/*/derivlabConfigVersion.cmake)
list(LENGTH config_files n_config)
if(NOT pc_files OR NOT n_config EQUAL 2 OR NOT EXISTS ${prefix}/include/derivlab/version.h)
  message(FATAL_ERROR "the install in ${prefix} lacks derivlab.pc, the config files or version.h")
endif()

# Each library in LIBS is installed static and shared, the shared one with its SONAME (0.x:
# major.minor).
string(REGEX MATCH "^[0-9]+\\.[0-9]+" major_minor "${VERSION}")
foreach(lib IN LISTS LIBS)
  file(GLOB_RECURSE shared_libs ${prefix}/*/lib${lib}.so)
  file(GLOB_RECURSE static_libs ${prefix}/*/lib${lib}.a)
  if(NOT shared_libs OR NOT static_libs)
    message(FATAL_ERROR "the install in ${prefix} lacks lib${lib}.so or lib${lib}.a")
  endif()
  list(GET shared_libs 0 shared_lib)
  get_filename_component(libdir ${shared_lib} DIRECTORY)
  run("readelf -d lib${lib}.so" readelf -d ${shared_lib})
  string(REGEX MATCH "Library soname: \\[([^]]*)\\]" soname "${out}")
  set(soname "${CMAKE_MATCH_1}")
  if(NOT soname STREQUAL "lib${lib}.so.${major_minor}")
    message(FATAL_ERROR "${shared_lib}: SONAME '${soname}', expected lib${lib}.so.${major_minor}")
  endif()
endforeach()

if(MODE STREQUAL "cmake")
  # Only the install prefix: the consumer must not see derivlab's source or build tree.
  set(forbidden)
  foreach(p IN LISTS FORBID)
    list(APPEND forbidden -DCMAKE_DISABLE_FIND_PACKAGE_${p}=TRUE)
  endforeach()
  run("configure the consumer" ${CMAKE_COMMAND} -S ${CONSUMER} -B ${WORK}/build
      -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_CXX_COMPILER=${CXX} -DCMAKE_BUILD_TYPE=Release
      ${forbidden})
  run("build the consumer" ${CMAKE_COMMAND} --build ${WORK}/build)
  set(exe ${WORK}/build/consumer)
  # The package refuses what it does not have: another minor version, an unknown component.
  foreach(case IN ITEMS "0.3 REQUIRED COMPONENTS estimator|requested version \"0.3\""
                        "0.2 REQUIRED COMPONENTS lab|has no component \"lab\"")
    string(REPLACE "|" ";" case "${case}")
    list(GET case 0 request)
    list(GET case 1 reason)
    string(MAKE_C_IDENTIFIER "${request}" name)
    file(WRITE ${WORK}/${name}/CMakeLists.txt
         "cmake_minimum_required(VERSION 3.25)\nproject(refused LANGUAGES CXX)\n"
         "find_package(derivlab ${request})\n")
    execute_process(COMMAND ${CMAKE_COMMAND} -S ${WORK}/${name} -B ${WORK}/${name}/build
                            -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_CXX_COMPILER=${CXX}
                    RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
    string(FIND "${err}" "${reason}" at)
    if(rc EQUAL 0 OR at EQUAL -1)
      message(FATAL_ERROR "find_package(derivlab ${request}) against ${prefix}: expected a "
                          "failure saying '${reason}', got (${rc}):\n${err}")
    endif()
    message(STATUS "find_package(derivlab ${request}) refused: ok")
  endforeach()
elseif(MODE STREQUAL "pkgconfig")
  list(GET pc_files 0 pc_file)
  get_filename_component(pc_dir ${pc_file} DIRECTORY)
  set(ENV{PKG_CONFIG_PATH} ${pc_dir})
  execute_process(COMMAND pkg-config --cflags --libs derivlab RESULT_VARIABLE rc
                  OUTPUT_VARIABLE flags ERROR_VARIABLE err OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "pkg-config --cflags --libs derivlab failed:\n${err}")
  endif()
  separate_arguments(flags UNIX_COMMAND "${flags}")
  set(exe ${WORK}/consumer)
  run("compile the consumer with pkg-config's flags" ${CXX} -std=c++20 ${CONSUMER}/main.cpp
      ${flags} -o ${exe})
  # -lderivlab_estimator is the shared library where both are: found through the loader's path.
  set(ENV{LD_LIBRARY_PATH} ${libdir})
else()
  message(FATAL_ERROR "consumer_test.cmake: MODE ${MODE} is not cmake or pkgconfig")
endif()
run("run the consumer" ${exe})
if(EXISTS ${WORK}/build/consumer_shared)
  run("readelf -d consumer_shared" readelf -d ${WORK}/build/consumer_shared)
  foreach(lib IN LISTS NEEDED)
    if(NOT out MATCHES "NEEDED[^\n]*lib${lib}\\.so\\.${major_minor}")
      message(FATAL_ERROR "consumer_shared does not need lib${lib}.so.${major_minor}:\n${out}")
    endif()
  endforeach()
  run("run the consumer on the shared library" ${WORK}/build/consumer_shared)
endif()
