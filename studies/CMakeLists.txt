# Spreading studies: the paper's geometry, the bed's fill, the bed analysis, the study's config,
# its cases and their sweep. Stands on the powder floor (the paper's powder, the slope fit of the
# heap) and io/; cases are shared among MPI ranks through parallel/.
add_library(powderbed_studies
  spreading_geometry.cpp bed_fill.cpp bed_analysis.cpp spread_config.cpp sweep_points.cpp spread_study.cpp case_stages.cpp case_json.cpp
  spread_checkpoint.cpp spread_aggregate.cpp spread_sweep.cpp)
target_include_directories(powderbed_studies PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(powderbed_studies PUBLIC powderbed_powder powderbed_io powderbed_parallel
                      nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)
