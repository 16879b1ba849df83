add_subdirectory(core)
# The process and the report tool need the DDS runtime and the evaluator; built once those exist.
if(TARGET vantage_dds AND TARGET vantage_robot)
  add_subdirectory(node)
endif()
if(TARGET evaluator_core AND TARGET vantage_robot)
  add_subdirectory(report)
endif()
