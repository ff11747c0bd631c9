cell_cc_binary(NAME cell-sim-view SRCS main.cc DEPS cell::sim_core CLI11::CLI11)
