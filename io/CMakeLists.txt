# I/O at the edge of the engine: YAML scene files, HDF5 particle states, JSON summaries.
add_library(powderbed_io
  input_error.cpp yaml_reader.cpp yaml_override.cpp material_schema.cpp
  scene.cpp scene_objects.cpp scene_checks.cpp scene_build.cpp
  job_size.cpp hdf5_writer.cpp hdf5_reader.cpp snapshot_file.cpp checkpoint_file.cpp progress.cpp xdmf.cpp wall_mesh.cpp json_writer.cpp atomic_file.cpp version.cpp)
target_include_directories(powderbed_io PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(powderbed_io PUBLIC powderbed_core yaml-cpp nlohmann_json::nlohmann_json
                      PRIVATE HDF5::HDF5)
# Only version.cpp sees the revision (generated/git_revision.h, rewritten at every build when it
# changes), so a new commit recompiles one file.
add_dependencies(powderbed_io git_revision)
target_include_directories(powderbed_io PRIVATE ${CMAKE_BINARY_DIR}/generated)
set_source_files_properties(version.cpp PROPERTIES
  COMPILE_DEFINITIONS "POWDERBED_VERSION_STRING=\"${PROJECT_VERSION}\""
  OBJECT_DEPENDS ${CMAKE_BINARY_DIR}/generated/git_revision.h)
