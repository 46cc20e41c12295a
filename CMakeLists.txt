cmake_minimum_required(VERSION 3.22)
project(PowderBed VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

option(POWDERBED_NATIVE "Compile for the host CPU (-march=native, 512-bit vectors where the CPU has them)" ON)
option(POWDERBED_BUILD_TESTS "Build the GoogleTest suite" ON)
set(POWDERBED_CODE_FLAGS "")
if(POWDERBED_NATIVE)
  list(APPEND POWDERBED_CODE_FLAGS -march=native -mprefer-vector-width=512)
endif()
# Reproducible to the bit on every x86-64 build, native or not: no fused multiply-add contraction
# (scalar and vector code then round alike), and Eigen's own SSE code for 3-vectors is off, so that
# the compiler can vectorise the contact loop across contacts (docs/performance.md).
list(APPEND POWDERBED_CODE_FLAGS -ffp-contract=off -DEIGEN_DONT_VECTORIZE)
add_compile_options(${POWDERBED_CODE_FLAGS})
# Written into bench results, so that timings say what they were built with.
string(TOUPPER "${CMAKE_BUILD_TYPE}" _build_type)
list(JOIN POWDERBED_CODE_FLAGS " " _code_flags)
set(POWDERBED_COMPILE_FLAGS
    "${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} ${CMAKE_CXX_FLAGS_${_build_type}} ${_code_flags}")
add_compile_options(-Wall -Wextra)
# sqrt without errno lets the compiler inline it; no other floating-point semantics change.
add_compile_options(-fno-math-errno)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(NLopt REQUIRED)

# Version and source revision, written into every result so it can be rerun. The revision is
# looked up at every build (cmake/git_revision.cmake), not frozen at configure time.
add_custom_target(git_revision ALL
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUT=${CMAKE_BINARY_DIR}/generated/git_revision.h
          -P ${CMAKE_SOURCE_DIR}/cmake/git_revision.cmake
  BYPRODUCTS ${CMAKE_BINARY_DIR}/generated/git_revision.h
  COMMENT "Source revision")

add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(parallel)
add_subdirectory(powder)
add_subdirectory(calibration)
add_subdirectory(studies)
add_subdirectory(apps)

if(POWDERBED_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
