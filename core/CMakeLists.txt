# The DEM engine: Eigen and OpenMP only (no YAML, no HDF5).
add_library(powderbed_core
  material.cpp particles.cpp walls.cpp neighbor_list.cpp simulation.cpp simulation_state.cpp contact_forces.cpp
  timestep.cpp insertion.cpp)
target_include_directories(powderbed_core PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(powderbed_core PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX)
