# cell-grasp: collision-aware, reachable grasps and placements, ranked. core/ is pure C++;
# grpc/ adapts it; main.cc wires.
add_subdirectory(core)
add_subdirectory(grpc)
cell_cc_binary(NAME cell-grasp SRCS main.cc DEPS cell::grasp_grpc)
