# cell-motion: URDF-driven motion planning (IK, OMPL + exact FCL validation, Cartesian segments,
# time parameterization). core/ is pure C++; grpc/ adapts it; main.cc wires.
add_subdirectory(core)
add_subdirectory(grpc)
cell_cc_binary(NAME cell-motion SRCS main.cc
  DEPS cell::motion_grpc cell::common_grpc cell::motion_proto)
