# Work distribution over MPI ranks (parallel/mpi_world.*), shared by the spreading study and the
# calibration; a library of its own so that core/ stays Eigen + OpenMP only.
add_library(powderbed_parallel mpi_world.cpp job_runner.cpp)
target_link_libraries(powderbed_parallel PUBLIC OpenMP::OpenMP_CXX)
target_include_directories(powderbed_parallel PUBLIC ${CMAKE_SOURCE_DIR})

# MPI is optional (Debian: libopenmpi-dev, openmpi-bin); without it everything runs as rank 0 of 1.
# FindMPI fails hard when a compiler wrapper exists without its headers (openmpi-bin without
# libopenmpi-dev), so the header is looked for first, where the wrapper says it is.
option(POWDERBED_MPI "Distribute spreading cases and calibration evaluations over MPI ranks when MPI is found" ON)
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
  message(STATUS "PowderBed: MPI found, spread and calibrate distribute their work over ranks")
  target_compile_definitions(powderbed_parallel PRIVATE POWDERBED_WITH_MPI)
  target_link_libraries(powderbed_parallel PRIVATE MPI::MPI_CXX)
else()
  message(STATUS "PowderBed: no MPI (POWDERBED_MPI=OFF or mpi.h not found), spread and calibrate run on one machine")
endif()
