add_subdirectory(core)
add_subdirectory(node)
add_subdirectory(report)
