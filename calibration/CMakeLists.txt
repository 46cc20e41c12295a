# Virtual calibration experiments: angle of repose (cloud method) and slipping angle (tilted plate),
# and their YAML configs (config.cpp, through io's validated reader).
add_library(powderbed_calibration
  cloud.cpp repose.cpp slip.cpp slip_onset.cpp config.cpp)
target_include_directories(powderbed_calibration PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(powderbed_calibration PUBLIC powderbed_powder powderbed_io)

# Calibration search: grid, NLopt, surrogate and Newton strategies over the experiments above.
target_sources(powderbed_calibration PRIVATE
  calibrate.cpp calibrate_store.cpp calibrate_batch.cpp calibrate_config.cpp calibrate_report.cpp grid.cpp nlopt_search.cpp
  surrogate.cpp newton.cpp identifiability.cpp)
# Evaluations are shared among MPI ranks through parallel/.
target_link_libraries(powderbed_calibration PUBLIC NLopt::nlopt powderbed_parallel)
