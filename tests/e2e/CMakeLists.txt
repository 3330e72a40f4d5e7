mc_add_test(e2e DEPS mc_formats_stage)
# End-to-end beds with their own dependencies (fake GigE cameras, a SLURM
# cluster, shell pipelines) each have a subdirectory.
mc_add_subdirectories(.)
