mc_add_library(mc_util DEPS Threads::Threads CLI11::CLI11)
