// Reading the particle state files of hdf5_writer.hpp (tests, aggregation of results).
#include <filesystem>

#include "io/hdf5_handle.hpp"
#include "io/hdf5_writer.hpp"

namespace pb::io {

using detail::H5Handle;
using detail::h5_check;

namespace {

// Rows and columns of a 1-D or 2-D dataset.
std::pair<hsize_t, hsize_t> shape_of(hid_t set, const std::string& name) {
  H5Handle space(H5Dget_space(set), H5Sclose, "get the shape of " + name);
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank < 1 || rank > 2) throw std::runtime_error("HDF5: " + name + " is not 1-D or 2-D");
  hsize_t dims[2] = {0, 1};
  H5Sget_simple_extent_dims(space, dims, nullptr);
  return {dims[0], rank == 2 ? dims[1] : 1};
}

template <class T>
std::vector<T> read_array(hid_t file, const std::string& name, hid_t type, hsize_t columns) {
  H5Handle set(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose, "open dataset " + name);
  const auto [rows, cols] = shape_of(set, name);
  if (cols != columns)
    throw std::runtime_error("HDF5: " + name + " has " + std::to_string(cols) + " columns, expected " +
                             std::to_string(columns));
  std::vector<T> out(rows * cols);
  if (!out.empty()) h5_check(H5Dread(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()), "read " + name);
  return out;
}

std::vector<Vec3> read_vectors(hid_t file, const std::string& name) {
  const std::vector<double> flat = read_array<double>(file, name, H5T_NATIVE_DOUBLE, 3);
  std::vector<Vec3> out(flat.size() / 3);
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = Vec3(flat[3 * k], flat[3 * k + 1], flat[3 * k + 2]);
  return out;
}

template <class T>
T read_scalar_attribute(hid_t file, const char* name, hid_t type) {
  H5Handle attr(H5Aopen(file, name, H5P_DEFAULT), H5Aclose, std::string("open attribute ") + name);
  T value{};
  h5_check(H5Aread(attr, type, &value), std::string("read attribute ") + name);
  return value;
}

std::string read_string_attribute(hid_t file, const char* name) {
  H5Handle attr(H5Aopen(file, name, H5P_DEFAULT), H5Aclose, std::string("open attribute ") + name);
  H5Handle type(detail::h5_string_type(), H5Tclose, "create a string type");
  char* data = nullptr;
  h5_check(H5Aread(attr, type, &data), std::string("read attribute ") + name);
  std::string out = data ? data : "";
  H5free_memory(data);
  return out;
}

std::string read_string_dataset(hid_t file, const char* name) {
  H5Handle set(H5Dopen2(file, name, H5P_DEFAULT), H5Dclose, std::string("open dataset ") + name);
  H5Handle type(detail::h5_string_type(), H5Tclose, "create a string type");
  char* data = nullptr;
  h5_check(H5Dread(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, &data), std::string("read ") + name);
  std::string out = data ? data : "";
  H5free_memory(data);
  return out;
}

std::vector<std::uint64_t> read_seeds(hid_t file) {
  if (H5Aexists(file, "seed") <= 0) return {};
  H5Handle attr(H5Aopen(file, "seed", H5P_DEFAULT), H5Aclose, "open attribute seed");
  H5Handle space(H5Aget_space(attr), H5Sclose, "get the shape of seed");
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  std::vector<std::uint64_t> out(static_cast<std::size_t>(std::max<hssize_t>(n, 0)));
  if (!out.empty()) h5_check(H5Aread(attr, H5T_NATIVE_UINT64, out.data()), "read attribute seed");
  return out;
}

}  // namespace

ParticleState read_particle_state(const std::string& path) {
  detail::h5_silence_errors();
  if (!std::filesystem::is_regular_file(path)) throw std::runtime_error("no such file: " + path);
  try {
    H5Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, "open " + path);
    ParticleState s;
    s.position = read_vectors(file, "/particles/position");
    s.velocity = read_vectors(file, "/particles/velocity");
    s.angular_velocity = read_vectors(file, "/particles/angular_velocity");
    s.diameter = read_array<double>(file, "/particles/diameter", H5T_NATIVE_DOUBLE, 1);
    s.id = read_array<std::int64_t>(file, "/particles/id", H5T_NATIVE_INT64, 1);
    s.material = read_array<std::int32_t>(file, "/particles/material", H5T_NATIVE_INT32, 1);
    if (H5Lexists(file, "/particles/fixed", H5P_DEFAULT) > 0)
      s.fixed = read_array<std::uint8_t>(file, "/particles/fixed", H5T_NATIVE_UINT8, 1);
    const std::size_t n = s.id.size();
    if (!s.fixed.empty() && s.fixed.size() != n) throw std::runtime_error("HDF5: /particles/fixed differs in length");
    if (s.position.size() != n || s.velocity.size() != n || s.angular_velocity.size() != n ||
        s.diameter.size() != n || s.material.size() != n)
      throw std::runtime_error("HDF5: the /particles datasets differ in length");
    s.config = read_string_dataset(file, "/config");
    s.time_s = read_scalar_attribute<double>(file, "time_s", H5T_NATIVE_DOUBLE);
    s.timestep_s = read_scalar_attribute<double>(file, "timestep_s", H5T_NATIVE_DOUBLE);
    s.step = read_scalar_attribute<std::int64_t>(file, "step", H5T_NATIVE_INT64);
    s.powderbed_version = read_string_attribute(file, "powderbed_version");
    s.git_revision = read_string_attribute(file, "git_revision");
    s.seeds = read_seeds(file);
    return s;
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

}  // namespace pb::io
