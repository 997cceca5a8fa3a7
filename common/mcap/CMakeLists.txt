# MCAP files (https://mcap.dev/spec): derivlab's own writer and reader of the container the
# recorder stores DDS samples in, a small XCDR1 encoder/decoder and the decoding of recorded
# derivlab/measurement samples (no DDS). Needs only zstd (Debian's libzstd-dev); without it the library, `derivlab inspect` and their tests are left out.
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(ZSTD QUIET IMPORTED_TARGET libzstd)
endif()
if(TARGET PkgConfig::ZSTD)
  set(derivlab_zstd PkgConfig::ZSTD)
else()
  find_path(DERIVLAB_ZSTD_INCLUDE zstd.h)
  find_library(DERIVLAB_ZSTD_LIBRARY zstd)
  if(NOT DERIVLAB_ZSTD_INCLUDE OR NOT DERIVLAB_ZSTD_LIBRARY)
    message(STATUS "zstd not found (Debian: libzstd-dev): no derivlab_mcap, no `derivlab inspect`")
    return()
  endif()
  add_library(derivlab_zstd_lib UNKNOWN IMPORTED)
  set_target_properties(derivlab_zstd_lib PROPERTIES IMPORTED_LOCATION ${DERIVLAB_ZSTD_LIBRARY}
                        INTERFACE_INCLUDE_DIRECTORIES ${DERIVLAB_ZSTD_INCLUDE})
  set(derivlab_zstd derivlab_zstd_lib)
endif()

add_library(derivlab_mcap STATIC src/crc32.cpp src/bytes.cpp src/records.cpp src/sink.cpp
            src/writer.cpp src/reader.cpp src/measurements.cpp src/recorded_run.cpp)
target_include_directories(derivlab_mcap PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(derivlab_mcap PUBLIC derivlab::version PRIVATE ${derivlab_zstd})
set_target_properties(derivlab_mcap PROPERTIES EXPORT_NAME mcap)
add_library(derivlab::mcap ALIAS derivlab_mcap)
