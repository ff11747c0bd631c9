add_subdirectory(cellctl)
add_subdirectory(cell-bench)
add_subdirectory(sim-view)
add_subdirectory(partgen)
