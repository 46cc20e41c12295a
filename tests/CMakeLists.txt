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
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endforeach()
