# Middleware-free shared libraries, then the DDS runtime.
foreach(lib core geometry logging config sensor_model scene kinematics robot map mcap dds node)
  add_subdirectory(${lib})
endforeach()
