# cmake -DSOURCE=<derivlab source> -DWORK=<build folder> -DCXX=<clang++> -DCC=<clang>
#       -DCOMPONENTS=a,b,... -DTARGETS=x,y,... [-DLAUNCHER=<ccache>] [-DJOBS=N]
#       -P sanitize_build.cmake
# Configures derivlab in WORK with clang, AddressSanitizer, UndefinedBehaviorSanitizer (every
# finding fatal) and libFuzzer's coverage instrumentation, restricted to the folders COMPONENTS,
# and builds only TARGETS (the fuzz harnesses and the sanitized unit tests).
foreach(var SOURCE WORK CXX CC COMPONENTS TARGETS)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "sanitize_build.cmake: -D${var}= is missing")
  endif()
endforeach()
if(NOT JOBS)
  set(JOBS 2)
endif()
string(REPLACE "," ";" components "${COMPONENTS}")
string(REPLACE "," ";" targets "${TARGETS}")

function(run what)
  string(TIMESTAMP start "%s")
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  string(TIMESTAMP end "%s")
  math(EXPR took "${end} - ${start}")
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}) after ${took} s:\n${ARGN}\n${out}\n${err}")
  endif()
  message(STATUS "${what}: ok (${took} s)")
endfunction()

set(launchers)
if(LAUNCHER)
  set(launchers -DCMAKE_CXX_COMPILER_LAUNCHER=${LAUNCHER} -DCMAKE_C_COMPILER_LAUNCHER=${LAUNCHER})
endif()
# -O1 with line tables: stacks name file and line, at a fraction of -g's compile time.
set(flags "-O1 -gline-tables-only -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all -fsanitize=fuzzer-no-link")
# The folder list goes in an initial cache: a list does not survive execute_process's arguments.
file(MAKE_DIRECTORY ${WORK})
file(WRITE ${WORK}/components.cmake "set(DERIVLAB_COMPONENTS \"${components}\" CACHE STRING \"\")\n")
run("configure the sanitized tree"
    ${CMAKE_COMMAND} -C ${WORK}/components.cmake -S ${SOURCE} -B ${WORK} -DDERIVLAB_SANITIZE_TREE=ON
    -DDERIVLAB_BUILD_BENCH=OFF -DCMAKE_BUILD_TYPE=Sanitize
    -DCMAKE_CXX_COMPILER=${CXX} -DCMAKE_C_COMPILER=${CC} ${launchers}
    "-DCMAKE_CXX_FLAGS_SANITIZE=${flags}" "-DCMAKE_C_FLAGS_SANITIZE=${flags}"
    "-DCMAKE_EXE_LINKER_FLAGS_SANITIZE=-fsanitize=address,undefined")
run("build ${targets}" ${CMAKE_COMMAND} --build ${WORK} -j ${JOBS} --target ${targets})
