add_subdirectory(cellctl)
add_subdirectory(cell-bench)
