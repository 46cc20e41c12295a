# The powder floor: what calibration/ and studies/ share above the engine. The powder of an
# experiment or a study (materials, size distribution, time step), the paper's powder, and the
# five-point slope fit that reads a pile's or a heap's angle. Depends on the core only.
add_library(powderbed_powder powder.cpp repose_extractor.cpp)
target_include_directories(powderbed_powder PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(powderbed_powder PUBLIC powderbed_core)
