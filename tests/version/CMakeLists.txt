# `--version` of every derivlab executable that this build has, run as a user runs it.
set(derivlab_versioned_binaries "")
foreach(exe IN ITEMS derivlab derivlab-plant derivlab-estimator derivlab-monitor derivlab-controller
                     derivlab-diagnosis derivlab-health)
  if(TARGET ${exe})
    list(APPEND derivlab_versioned_binaries ${exe})
  endif()
endforeach()
list(JOIN derivlab_versioned_binaries "," derivlab_versioned_binaries_csv)
derivlab_gtest(derivlab_version_test SOURCES version_test.cpp LIBS derivlab::version
               LABELS unit TIMEOUT 60)
target_compile_definitions(derivlab_version_test PRIVATE
  DERIVLAB_VERSIONED_BINARIES="${derivlab_versioned_binaries_csv}")
if(derivlab_versioned_binaries)
  add_dependencies(derivlab_version_test ${derivlab_versioned_binaries})
endif()
