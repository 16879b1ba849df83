# One folder per process: <name>/core is the pure algorithm library, <name>/node the DDS process.
foreach(service sensor_sim scip arm_sim evaluator mapping registration nbv motion coordinator recorder replay tools)
  add_subdirectory(${service})
endforeach()
