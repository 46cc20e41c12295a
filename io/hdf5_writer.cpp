#include "io/hdf5_writer.hpp"

#include <algorithm>
#include <numeric>

#include "io/atomic_file.hpp"
#include "io/hdf5_handle.hpp"
#include "io/version.hpp"

namespace pb::io {

using detail::H5Handle;
using detail::h5_check;

ParticleState capture_state(const Simulation& sim, const std::string& config_yaml,
                            const std::vector<std::uint64_t>& seeds) {
  const Particles& P = sim.particles();
  std::vector<std::size_t> order(P.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return P.id[a] < P.id[b]; });
  ParticleState s;
  for (std::size_t k : order) {
    s.position.push_back(P.position[k]);
    s.velocity.push_back(P.velocity[k]);
    s.angular_velocity.push_back(P.angular_velocity[k]);
    s.diameter.push_back(2.0 * P.radius[k]);
    s.id.push_back(P.id[k]);
    s.material.push_back(P.material[k]);
  }
  if (std::any_of(order.begin(), order.end(), [&](std::size_t k) { return P.is_fixed(k); }))
    for (std::size_t k : order) s.fixed.push_back(P.is_fixed(k) ? 1 : 0);
  s.time_s = sim.time();
  s.timestep_s = sim.timestep();
  s.step = sim.step_count();
  s.powderbed_version = version();
  s.git_revision = git_revision();
  s.config = config_yaml;
  s.seeds = seeds;
  return s;
}

namespace {

void write_array(hid_t group, const char* name, hid_t type, const void* data, hsize_t rows,
                 hsize_t columns) {
  const hsize_t dims[2] = {rows, columns};
  H5Handle space(H5Screate_simple(columns > 1 ? 2 : 1, dims, nullptr), H5Sclose, "create a dataspace");
  H5Handle set(H5Dcreate2(group, name, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose,
               std::string("create dataset ") + name);
  if (rows > 0) h5_check(H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), std::string("write ") + name);
}

void write_vectors(hid_t group, const char* name, const std::vector<Vec3>& v) {
  std::vector<double> flat;
  flat.reserve(3 * v.size());
  for (const Vec3& x : v) flat.insert(flat.end(), {x[0], x[1], x[2]});
  write_array(group, name, H5T_NATIVE_DOUBLE, flat.data(), v.size(), 3);
}

void write_attribute(hid_t object, const char* name, hid_t type, const void* value, hsize_t count = 0) {
  const hsize_t dims[1] = {count};
  H5Handle space(count == 0 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, dims, nullptr), H5Sclose,
                 "create a dataspace");
  H5Handle attr(H5Acreate2(object, name, type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                std::string("create attribute ") + name);
  h5_check(H5Awrite(attr, type, value), std::string("write attribute ") + name);
}

void write_string_attribute(hid_t object, const char* name, const std::string& text) {
  H5Handle type(detail::h5_string_type(), H5Tclose, "create a string type");
  const char* data = text.c_str();
  write_attribute(object, name, type, &data);
}

void write_string_dataset(hid_t file, const char* name, const std::string& text) {
  H5Handle type(detail::h5_string_type(), H5Tclose, "create a string type");
  H5Handle space(H5Screate(H5S_SCALAR), H5Sclose, "create a dataspace");
  H5Handle set(H5Dcreate2(file, name, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose,
               std::string("create dataset ") + name);
  const char* data = text.c_str();
  h5_check(H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, &data), std::string("write ") + name);
}

void write_file(const std::string& path, const ParticleState& s) {
  H5Handle file(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose,
                "create " + path);
  {
    H5Handle group(H5Gcreate2(file, "particles", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                   "create group /particles");
    write_vectors(group, "position", s.position);
    write_vectors(group, "velocity", s.velocity);
    write_vectors(group, "angular_velocity", s.angular_velocity);
    write_array(group, "diameter", H5T_NATIVE_DOUBLE, s.diameter.data(), s.size(), 1);
    write_array(group, "id", H5T_NATIVE_INT64, s.id.data(), s.size(), 1);
    write_array(group, "material", H5T_NATIVE_INT32, s.material.data(), s.size(), 1);
    if (!s.fixed.empty()) write_array(group, "fixed", H5T_NATIVE_UINT8, s.fixed.data(), s.size(), 1);
  }
  write_string_dataset(file, "config", s.config);
  write_attribute(file, "time_s", H5T_NATIVE_DOUBLE, &s.time_s);
  write_attribute(file, "timestep_s", H5T_NATIVE_DOUBLE, &s.timestep_s);
  write_attribute(file, "step", H5T_NATIVE_INT64, &s.step);
  write_string_attribute(file, "powderbed_version", s.powderbed_version);
  write_string_attribute(file, "git_revision", s.git_revision);
  if (!s.seeds.empty()) write_attribute(file, "seed", H5T_NATIVE_UINT64, s.seeds.data(), s.seeds.size());
  h5_check(H5Fflush(file, H5F_SCOPE_GLOBAL), "flush " + path);
}

}  // namespace

void write_particle_state(const std::string& path, const ParticleState& state) {
  detail::h5_silence_errors();
  write_atomically(path, [&](const std::string& temporary) { write_file(temporary, state); });
}

}  // namespace pb::io
