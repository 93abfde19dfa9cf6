# The core libraries, one concept per folder; dependencies point one way:
#   core <- numerics <- optics <- materials, models <- tracer <- measurement <- cli
#   io (result files written atomically, plots through gnuplot) serves campaign, fit, validation and the commands.
# Optics knows nothing of meshes or Modbus.


add_subdirectory(core)
add_subdirectory(numerics)
add_subdirectory(io)
add_subdirectory(optics)
add_subdirectory(materials)
add_subdirectory(models)
add_subdirectory(stability)
add_subdirectory(tracer)
add_subdirectory(measurement)
add_subdirectory(validation)
add_subdirectory(campaign)
add_subdirectory(fit)
add_subdirectory(report)
add_subdirectory(cli)
