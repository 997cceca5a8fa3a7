# derivlab/mcap: the MCAP writer and reader (round trips, damaged files, a full disk) and the
# CDR helper; and the check of a derivlab file by the format's reference TypeScript reader.
if(NOT TARGET derivlab_mcap)
  return()  # no zstd: no MCAP library
endif()
derivlab_gtest(derivlab_mcap_test SOURCES writer_reader_test.cpp cdr_test.cpp crc32_test.cpp LIBS derivlab::mcap
               LABELS mcap TIMEOUT 120)
target_include_directories(derivlab_mcap_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# `derivlab inspect`, run as a user runs it.
if(TARGET derivlab)
  derivlab_gtest(derivlab_inspect_test SOURCES inspect_test.cpp
                 LIBS derivlab::mcap nlohmann_json::nlohmann_json LABELS cli TIMEOUT 120)
  target_include_directories(derivlab_inspect_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_dependencies(derivlab_inspect_test derivlab)
  # `derivlab estimate --input RUN.mcap`, against the same rows as a CSV.
  derivlab_gtest(derivlab_estimate_mcap_test SOURCES estimate_recording_test.cpp
                 LIBS derivlab::mcap nlohmann_json::nlohmann_json LABELS cli TIMEOUT 120)
  add_dependencies(derivlab_estimate_mcap_test derivlab)
endif()

# The format's reference TypeScript reader (@mcap/core, @foxglove/omgidl-serialization, pinned
# by node/package-lock.json and installed with `npm ci` into the build tree) reads a file this
# writer wrote and compares every message with what was written. Needs node, npm and the npm
# registry; fails with a clear message without them.
add_executable(derivlab_mcap_reference_sample reference_sample.cpp)
target_include_directories(derivlab_mcap_reference_sample PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(derivlab_mcap_reference_sample PRIVATE derivlab::mcap
                      nlohmann_json::nlohmann_json)
add_test(NAME derivlab_mcap_reference_reader
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/node/run_check.sh
                 ${CMAKE_CURRENT_SOURCE_DIR}/node ${CMAKE_CURRENT_BINARY_DIR}/node
                 $<TARGET_FILE:derivlab_mcap_reference_sample> ${CMAKE_CURRENT_BINARY_DIR}/work)
set_tests_properties(derivlab_mcap_reference_reader PROPERTIES LABELS "node;mcap" TIMEOUT 300)
