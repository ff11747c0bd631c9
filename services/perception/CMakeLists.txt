# cell-perception: parts in the bin from their CAD model (PPF or FPFH + RANSAC, ICP,
# verification, pickability) and station localization. core/ is pure C++; grpc/ adapts it;
# main.cc wires.
add_subdirectory(core)
add_subdirectory(grpc)
cell_cc_binary(NAME cell-perception SRCS main.cc
  DEPS cell::perception_grpc cell::perception_dnn cell::common_grpc cell::perception_proto)
