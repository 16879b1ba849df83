# Registration: the object model S, ICP against it, fusion, mesh output (core) and the process (node).
add_subdirectory(core)
add_subdirectory(node)
