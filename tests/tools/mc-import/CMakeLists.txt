mc_add_test(import DEPS mc_import_lib)
# The command-line tests run the built executable.
add_dependencies(import_import_test mc-import)
# mc-export's C3D files are read back here (the test skips without it).
if(TARGET mc-export)
  add_dependencies(import_import_test mc-export)
endif()
# mc-eval scores the imported files (the test skips without it).
if(TARGET mc-eval)
  add_dependencies(import_import_test mc-eval)
endif()
