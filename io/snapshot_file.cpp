#include "io/snapshot_file.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numeric>
#include <system_error>

#include "io/hdf5_handle.hpp"
#include "io/xdmf.hpp"

namespace fs = std::filesystem;

namespace pb::io {

namespace {

using detail::H5Handle;
using detail::h5_check;

void h5_array(hid_t group, const char* name, hid_t type, const void* data, hsize_t rows, hsize_t columns) {
  const hsize_t dims[2] = {rows, columns};
  H5Handle space(H5Screate_simple(columns > 1 ? 2 : 1, dims, nullptr), H5Sclose, "create a dataspace");
  H5Handle set(H5Dcreate2(group, name, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose,
               std::string("create dataset ") + name);
  if (rows > 0)
    h5_check(H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), std::string("write ") + name);
}

void h5_vectors(hid_t group, const char* name, const std::vector<Vec3>& v) {
  std::vector<double> flat;
  flat.reserve(3 * v.size());
  for (const Vec3& x : v) flat.insert(flat.end(), {x[0], x[1], x[2]});
  h5_array(group, name, H5T_NATIVE_DOUBLE, flat.data(), v.size(), 3);
}

void h5_attribute(hid_t object, const char* name, hid_t type, const void* value) {
  H5Handle space(H5Screate(H5S_SCALAR), H5Sclose, "create a dataspace");
  H5Handle attr(H5Acreate2(object, name, type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                std::string("create attribute ") + name);
  h5_check(H5Awrite(attr, type, value), std::string("write attribute ") + name);
}

void h5_double(hid_t object, const char* name, double v) {
  h5_attribute(object, name, H5T_NATIVE_DOUBLE, &v);
}

void h5_string(hid_t object, const char* name, const std::string& text) {
  H5Handle type(detail::h5_string_type(), H5Tclose, "create a string type");
  const char* data = text.c_str();
  h5_attribute(object, name, type, &data);
}

// M of kXdmfConnectivity: the largest particle count of the final state and the snapshots.
std::size_t connectivity_length(const ParticleState& final_state, const std::vector<StateSnapshot>& snapshots) {
  std::size_t m = final_state.size();
  for (const StateSnapshot& s : snapshots) m = std::max(m, s.state.size());
  return m;
}

}  // namespace

void SnapshotRecorder::offer(const Simulation& sim, const std::string& stage,
                             std::vector<std::pair<std::string, double>> numbers) {
  if (!(interval_ > 0.0)) return;
  const double t = sim.time();
  if (t + 0.5 * sim.timestep() < next_) return;
  StateSnapshot s;
  s.time = t;
  s.step = sim.step_count();
  s.stage = stage;
  s.numbers = std::move(numbers);
  for (std::size_t w = 0; w < sim.walls().size(); ++w) s.wall_offsets.push_back(sim.wall_offset(w));
  s.state = capture_state(sim, "", {});
  snapshots_.push_back(std::move(s));
  next_ = (std::floor(t / interval_ + 1e-9) + 1.0) * interval_;
}

void write_state_with_snapshots(const std::string& path, const ParticleState& final_state,
                                const std::vector<StateSnapshot>& snapshots, double interval_s,
                                const ResultAttributes& attributes) {
  const std::string partial = path + ".partial";
  try {
    write_particle_state(partial, final_state);
    detail::h5_silence_errors();
    {
      H5Handle file(H5Fopen(partial.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose, "open " + partial);
      for (const auto& [name, text] : attributes.strings) h5_string(file, name.c_str(), text);
      for (const auto& [name, value] : attributes.numbers) h5_double(file, name.c_str(), value);
      H5Handle group(H5Gcreate2(file, "snapshots", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                     "create group /snapshots");
      h5_double(group, "interval_s", interval_s);
      for (std::size_t k = 0; k < snapshots.size(); ++k) {
        const StateSnapshot& s = snapshots[k];
        char name[32];
        std::snprintf(name, sizeof name, "%06zu", k);
        H5Handle g(H5Gcreate2(group, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                   std::string("create group /snapshots/") + name);
        h5_vectors(g, "position", s.state.position);
        h5_vectors(g, "velocity", s.state.velocity);
        h5_array(g, "diameter", H5T_NATIVE_DOUBLE, s.state.diameter.data(), s.state.size(), 1);
        h5_array(g, "id", H5T_NATIVE_INT64, s.state.id.data(), s.state.size(), 1);
        h5_double(g, "time_s", s.time);
        h5_attribute(g, "step", H5T_NATIVE_INT64, &s.step);
        h5_string(g, "stage", s.stage);
        for (const auto& [key, value] : s.numbers) h5_double(g, key.c_str(), value);
      }
      std::vector<std::int64_t> index(connectivity_length(final_state, snapshots));
      std::iota(index.begin(), index.end(), std::int64_t{0});
      h5_array(file, kXdmfConnectivity, H5T_NATIVE_INT64, index.data(), index.size(), 1);
      detail::h5_check(H5Fflush(file, H5F_SCOPE_GLOBAL), "flush " + partial);
    }
    fs::rename(partial, path);
  } catch (...) {
    std::error_code ignored;
    fs::remove(partial, ignored);
    throw;
  }
}

void write_result_files(const std::string& path, const Simulation& sim, const ParticleState& final_state,
                        const SnapshotRecorder& recorder, const ResultAttributes& attributes) {
  const auto& snapshots = recorder.snapshots();
  write_state_with_snapshots(path, final_state, snapshots, recorder.interval(), attributes);
  std::vector<XdmfFrame> frames;
  char group[48];
  for (std::size_t k = 0; k < snapshots.size(); ++k) {
    std::snprintf(group, sizeof group, "/snapshots/%06zu", k);
    frames.push_back({snapshots[k].time, snapshots[k].state.size(), group,
                      wall_mesh(sim.walls(), snapshots[k].wall_offsets, sim.settings().domain)});
  }
  if (frames.empty() || final_state.time_s > frames.back().time) {
    std::vector<Vec3> offsets;
    for (std::size_t w = 0; w < sim.walls().size(); ++w) offsets.push_back(sim.wall_offset(w));
    frames.push_back({final_state.time_s, final_state.size(), "/particles",
                      wall_mesh(sim.walls(), offsets, sim.settings().domain)});
  }
  const fs::path h5(path);
  write_xdmf((h5.parent_path() / (h5.stem().string() + ".xmf")).string(), h5.filename().string(), frames,
             connectivity_length(final_state, snapshots));
}

}  // namespace pb::io
