# Every tests/test_*.cpp is its own GoogleTest executable, registered with ctest.
include(GoogleTest)
file(GLOB POWDERBED_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${POWDERBED_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE powderbed_app_lib GTest::gtest GTest::gtest_main HDF5::HDF5)
  target_compile_definitions(${name} PRIVATE
    POWDERBED_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    POWDERBED_BINARY="$<TARGET_FILE:powderbed>")
  # The commands the tests start take their --threads as given: under ctest -j2 the other core is
  # busy with another test, and the 1-against-2-thread comparisons must stay 2 threads.
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 ENVIRONMENT POWDERBED_IGNORE_LOAD=1)
endforeach()

# The rule that core/ depends on Eigen and OpenMP only, kept by the build: the engine's Hertz
# impact tests compiled a second time and linked against core alone (no yaml-cpp, HDF5 or
# anything above), and every include of every floor checked against the floors' table.
add_executable(test_engine_alone test_verification_hertz.cpp)
target_link_libraries(test_engine_alone PRIVATE powderbed_core GTest::gtest GTest::gtest_main)
gtest_discover_tests(test_engine_alone TEST_PREFIX engine_alone. DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME floors.EveryIncludeLooksDown COMMAND Python3::Interpreter ${CMAKE_SOURCE_DIR}/scripts/check_floors.py ${CMAKE_SOURCE_DIR})
