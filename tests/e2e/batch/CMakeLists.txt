# The batch tests: scripts/pipeline.mk (make -j -k over a session) and
# scripts/slurm/ (a job array on a single-node SLURM cluster started by the
# test). Shell scripts run by CTest; exit status 77 is a skip (not root, no
# SLURM, no h5py) with the reason printed.
foreach(name make slurm)
  add_test(NAME e2e_batch_${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${name}_test.sh)
  set_tests_properties(e2e_batch_${name} PROPERTIES
    ENVIRONMENT "MC_BIN_DIR=${PROJECT_BINARY_DIR}/bin;MC_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
    SKIP_RETURN_CODE 77
    TIMEOUT 900)
endforeach()
