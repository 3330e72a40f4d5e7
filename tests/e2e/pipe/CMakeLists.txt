# Shell pipelines: every stage reads stdin and writes stdout with '-'.
mc_add_test(pipe DEPS mc_formats_stage mc_util)
target_compile_definitions(pipe_pipeline_test PRIVATE
  MC_SAME_DATA_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/same_data.py")
