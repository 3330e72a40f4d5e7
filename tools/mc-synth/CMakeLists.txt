mc_add_tool(mc-synth DEPS mc_kinematics mc_formats_stage mc_formats_subject mc_formats_calibration)
target_compile_definitions(mc_synth_lib PRIVATE MC_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
