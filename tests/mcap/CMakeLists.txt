# derivlab/mcap: the MCAP writer and reader (round trips, damaged files, a full disk) and the
# CDR helper; and the check of a derivlab file by the format's reference TypeScript reader.
if(NOT TARGET derivlab_mcap)
  return()  # no zstd: no MCAP library
endif()
derivlab_gtest(derivlab_mcap_test SOURCES mcap_test.cpp cdr_test.cpp LIBS derivlab::mcap
               LABELS unit mcap TIMEOUT 120)
target_include_directories(derivlab_mcap_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
