# Fuzzing (libFuzzer) and the unit tests under AddressSanitizer + UndefinedBehaviorSanitizer.
#
# Both need a second build: clang, with -fsanitize=address,undefined and the fuzzer's coverage
# instrumentation. In a normal build this folder only adds the tests: derivlab_sanitize_build
# (sanitize_build.cmake) configures and builds that second tree in build/tests/fuzz/tree,
# restricted to the libraries the harnesses and DERIVLAB_SANITIZE_TESTS need (sources compiled
# there directly); then each harness runs for DERIVLAB_FUZZ_SECONDS on its seed corpus
# (label fuzz) and each unit-test executable of the list runs once (label sanitize). Inside the
# second tree (DERIVLAB_SANITIZE_TREE) this folder defines the harnesses (harnesses.cmake).
if(DERIVLAB_SANITIZE_TREE)
  include(${CMAKE_CURRENT_SOURCE_DIR}/harnesses.cmake)
  return()
endif()

find_program(DERIVLAB_CLANGXX NAMES clang++-14 clang++)
find_program(DERIVLAB_CLANG NAMES clang-14 clang)
if(NOT DERIVLAB_CLANGXX OR NOT DERIVLAB_CLANG)
  message(STATUS "no clang (Debian: clang libclang-rt-14-dev): no fuzz and sanitize tests")
  return()
endif()

include(${CMAKE_CURRENT_SOURCE_DIR}/targets.cmake)
set(DERIVLAB_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz harness runs in ctest")
set(tree ${CMAKE_CURRENT_BINARY_DIR}/tree)
set(launcher)
if(CMAKE_CXX_COMPILER_LAUNCHER)
  set(launcher -DLAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER})
endif()
list(JOIN DERIVLAB_SANITIZE_COMPONENTS "," components)
set(targets ${DERIVLAB_FUZZ_HARNESSES} ${DERIVLAB_SANITIZE_TESTS})
list(JOIN targets "," targets)
add_test(NAME derivlab_sanitize_build
         COMMAND ${CMAKE_COMMAND} -DSOURCE=${PROJECT_SOURCE_DIR} -DWORK=${tree}
                 -DCXX=${DERIVLAB_CLANGXX} -DCC=${DERIVLAB_CLANG} ${launcher}
                 -DCOMPONENTS=${components} -DTARGETS=${targets} -DJOBS=1
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/sanitize_build.cmake)
# One compiler at a time (-DJOBS=1): the build takes one of ctest's slots like any other test,
# so the rest of the suite runs beside it instead of waiting (as RUN_SERIAL with two compilers
# did, about 6 min of a fresh 2-core machine's run). COST starts it first: it is the longest
# test and the fuzz tests wait for it. From nothing it is about 750 s of compile on an idle core.
set_tests_properties(derivlab_sanitize_build PROPERTIES LABELS "fuzz;sanitize" TIMEOUT 3600
                     COST 10000 FIXTURES_SETUP derivlab_sanitize_tree)

# A report stops the test: halt on the first UBSan finding, with its stack.
set(sanitizer_env
  "ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=1"
  "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1"
  "CYCLONEDDS_URI=${DERIVLAB_DDS_URI}")
foreach(h IN LISTS DERIVLAB_FUZZ_HARNESSES)
  # New inputs go to a scratch corpus in the build tree; the committed seeds are read only.
  set(scratch ${CMAKE_CURRENT_BINARY_DIR}/runs/${h})
  add_test(NAME derivlab_${h}
           COMMAND ${tree}/bin/${h} -max_total_time=${DERIVLAB_FUZZ_SECONDS} -timeout=30
                   -rss_limit_mb=2048 -print_final_stats=1 -create_missing_dirs=1
                   -artifact_prefix=${scratch}/ ${scratch}/corpus
                   ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${h})
  set_tests_properties(derivlab_${h} PROPERTIES LABELS fuzz TIMEOUT 300
                       FIXTURES_REQUIRED derivlab_sanitize_tree ENVIRONMENT "${sanitizer_env}")
endforeach()
foreach(t IN LISTS DERIVLAB_SANITIZE_TESTS)
  add_test(NAME derivlab_sanitize_${t} COMMAND ${tree}/bin/${t})
  set_tests_properties(derivlab_sanitize_${t} PROPERTIES LABELS sanitize TIMEOUT 600
                       FIXTURES_REQUIRED derivlab_sanitize_tree ENVIRONMENT "${sanitizer_env}"
                       WORKING_DIRECTORY ${tree})
endforeach()
