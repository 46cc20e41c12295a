# Spreading studies: geometry, stages, bed analysis (depends on the core only).
add_library(powderbed_studies spreading_geometry.cpp bed_fill.cpp)
target_include_directories(powderbed_studies PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(powderbed_studies PUBLIC powderbed_core)

# The spreading study: bed analysis, config, cases and the sweep. It reuses the
# five-point repose extractor of calibration/ and io/, and calibration links powderbed_studies,
# so it is a library of its own. apps/ is added after this directory; a deferred call attaches
# the library to the commands (powderbed_app_lib) once that target exists.
add_library(powderbed_spreading bed_analysis.cpp spread_config.cpp sweep_points.cpp spread_study.cpp spread_checkpoint.cpp spread_aggregate.cpp
            spread_sweep.cpp)
target_include_directories(powderbed_spreading PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(powderbed_spreading PUBLIC powderbed_studies powderbed_calibration powderbed_io
                      powderbed_parallel nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)
# Cases are shared among MPI ranks through parallel/ (optional MPI, see parallel/CMakeLists.txt).

cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL cmake_language EVAL CODE [[
  if(TARGET powderbed_app_lib)
    target_link_libraries(powderbed_app_lib PUBLIC powderbed_spreading)
  endif()
]])
