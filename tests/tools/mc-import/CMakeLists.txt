mc_add_test(import DEPS mc_import_lib)
# The command-line tests run the built executable.
add_dependencies(import_import_test mc-import)
