# Spreading studies: geometry, stages, bed analysis (depends on the core only).
add_library(powderbed_studies spreading_geometry.cpp bed_fill.cpp)
target_include_directories(powderbed_studies PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(powderbed_studies PUBLIC powderbed_core)

# The spreading study (issue 6): bed analysis, config, cases and the sweep. It reuses the
# five-point repose extractor of calibration/ and io/, and calibration links powderbed_studies,
# so it is a library of its own. apps/ is added after this directory; a deferred call attaches
# the library to the commands (powderbed_app_lib) once that target exists.
add_library(powderbed_spreading bed_analysis.cpp spread_config.cpp spread_study.cpp spread_checkpoint.cpp spread_aggregate.cpp
            spread_sweep.cpp)
target_include_directories(powderbed_spreading PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(powderbed_spreading PUBLIC powderbed_studies powderbed_calibration powderbed_io
                      nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)

# MPI distribution of the cases across ranks is optional (Debian: libopenmpi-dev, openmpi-bin).
# FindMPI fails hard when a compiler wrapper exists without its headers (openmpi-bin without
# libopenmpi-dev), so the header is looked for first, where the wrapper says it is.
option(POWDERBED_MPI "Distribute spreading cases over MPI ranks when MPI is found" ON)
set(POWDERBED_WITH_MPI OFF)
if(POWDERBED_MPI)
  find_program(POWDERBED_MPICXX NAMES mpicxx mpic++ mpiCC)
  set(_pb_mpi_dirs "")
  if(POWDERBED_MPICXX)
    execute_process(COMMAND ${POWDERBED_MPICXX} --showme:incdirs OUTPUT_VARIABLE _pb_mpi_dirs
                    ERROR_QUIET OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _pb_mpi_rc)
    separate_arguments(_pb_mpi_dirs)
  endif()
  find_path(POWDERBED_MPI_HEADER_DIR mpi.h HINTS ${_pb_mpi_dirs} PATH_SUFFIXES openmpi mpich NO_CACHE)
  if(POWDERBED_MPI_HEADER_DIR)
    find_package(MPI COMPONENTS CXX QUIET)
    if(MPI_CXX_FOUND)
      set(POWDERBED_WITH_MPI ON)
    endif()
  endif()
endif()
if(POWDERBED_WITH_MPI)
  message(STATUS "PowderBed: MPI found, the spread command distributes cases over ranks")
  target_compile_definitions(powderbed_spreading PRIVATE POWDERBED_WITH_MPI)
  target_link_libraries(powderbed_spreading PUBLIC MPI::MPI_CXX)
else()
  message(STATUS "PowderBed: no MPI (mpi.h not found), the spread command runs on one machine")
endif()

cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL cmake_language EVAL CODE [[
  if(TARGET powderbed_app_lib)
    target_link_libraries(powderbed_app_lib PUBLIC powderbed_spreading)
  endif()
]])
