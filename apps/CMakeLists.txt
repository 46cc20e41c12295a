# The `powderbed` executable: one CLI11 app, each sub-command in its own apps/cmd_*.cpp.
# The commands form a library so that tests can link them too.
file(GLOB POWDERBED_COMMAND_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_library(powderbed_app_lib STATIC ${POWDERBED_COMMAND_SOURCES} bench_cpus.cpp cli_options.cpp command_log.cpp machine_load.cpp experiment_command.cpp bench_bed.cpp)
target_include_directories(powderbed_app_lib PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(powderbed_app_lib PUBLIC powderbed_studies powderbed_calibration powderbed_io CLI11::CLI11
                      nlohmann_json::nlohmann_json)

set_property(SOURCE cmd_bench.cpp APPEND PROPERTY COMPILE_DEFINITIONS
             "POWDERBED_COMPILE_FLAGS=\"${POWDERBED_COMPILE_FLAGS}\"")

add_executable(powderbed main.cpp)
target_link_libraries(powderbed PRIVATE powderbed_app_lib)
set_target_properties(powderbed PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# `powderbed report` runs studies/scripts/report.py: from an installed tree
# (share/powderbed/scripts beside bin/), else from this source tree (a fresh clone's build).
target_compile_definitions(powderbed_app_lib PRIVATE
  POWDERBED_SCRIPTS_DIR="${CMAKE_SOURCE_DIR}/studies/scripts")
include(GNUInstallDirs)
install(TARGETS powderbed RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${CMAKE_SOURCE_DIR}/studies/scripts/ DESTINATION ${CMAKE_INSTALL_DATADIR}/powderbed/scripts
        FILES_MATCHING PATTERN "*.py")
