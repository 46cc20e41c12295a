// Checkpoint files (checkpoint_file.hpp). One field list (visit_state) drives both the writer and
// the reader, so the two cannot drift apart.
#include "io/checkpoint_file.hpp"

#include <hdf5.h>

#include <cstdio>
#include <filesystem>
#include <sstream>
#include <type_traits>

#include "io/atomic_file.hpp"
#include "io/hdf5_handle.hpp"
#include "io/version.hpp"

namespace pb::io {

using detail::H5Handle;
using detail::h5_check;

static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 arrays are written as N x 3 doubles");

namespace {

constexpr const char* format_name = "powderbed-checkpoint";

template <class T>
hid_t h5_type() {
  if constexpr (std::is_same_v<T, double> || std::is_same_v<T, Vec3>) return H5T_NATIVE_DOUBLE;
  else if constexpr (std::is_signed_v<T>) {
    static_assert(sizeof(T) == 4 || sizeof(T) == 8);
    return sizeof(T) == 4 ? H5T_NATIVE_INT32 : H5T_NATIVE_INT64;
  } else {
    static_assert(sizeof(T) == 1 || sizeof(T) == 2 || sizeof(T) == 4 || sizeof(T) == 8);
    if constexpr (sizeof(T) == 1) return H5T_NATIVE_UINT8;
    else if constexpr (sizeof(T) == 2) return H5T_NATIVE_UINT16;
    else if constexpr (sizeof(T) == 4) return H5T_NATIVE_UINT32;
    else return H5T_NATIVE_UINT64;
  }
}

H5Handle make_group(hid_t parent, const std::string& name) {
  return H5Handle(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                  "create group " + name);
}

H5Handle open_group(hid_t parent, const std::string& name) {
  return H5Handle(H5Gopen2(parent, name.c_str(), H5P_DEFAULT), H5Gclose, "open group " + name);
}

std::string join_lines(const std::vector<std::pair<std::string, double>>& named) {
  std::string out;
  for (const auto& [name, value] : named) out += name + "\n";
  return out;
}

// Writes the fields of visit_state and friends into one HDF5 group.
class Writer {
 public:
  explicit Writer(hid_t group) : g_(group) {}

  template <class T>
  void array(const char* name, const std::vector<T>& v) {
    constexpr bool vectors = std::is_same_v<T, Vec3>;
    const hsize_t dims[2] = {v.size(), 3};
    H5Handle space(H5Screate_simple(vectors ? 2 : 1, dims, nullptr), H5Sclose, "create a dataspace");
    const hid_t type = h5_type<T>();
    H5Handle set(H5Dcreate2(g_, name, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose,
                 std::string("create dataset ") + name);
    if (!v.empty())
      h5_check(H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), std::string("write ") + name);
  }

  template <class T>
  void scalar(const char* name, const T& value) {
    if constexpr (std::is_same_v<T, bool>) {
      scalar(name, static_cast<std::uint8_t>(value));
    } else if constexpr (std::is_same_v<T, Vec3>) {
      const hsize_t dims[1] = {3};
      H5Handle space(H5Screate_simple(1, dims, nullptr), H5Sclose, "create a dataspace");
      attribute(name, H5T_NATIVE_DOUBLE, space, value.data());
    } else {
      H5Handle space(H5Screate(H5S_SCALAR), H5Sclose, "create a dataspace");
      attribute(name, h5_type<T>(), space, &value);
    }
  }
  void text(const char* name, const std::string& value) {
    H5Handle type(detail::h5_string_type(), H5Tclose, "create a string type");
    H5Handle space(H5Screate(H5S_SCALAR), H5Sclose, "create a dataspace");
    const char* data = value.c_str();
    attribute(name, type, space, &data);
  }
  void wall_motion(const std::vector<WallMotion>& motion) {
    std::vector<Vec3> velocity;
    std::vector<double> start, stop;
    for (const WallMotion& m : motion) {
      velocity.push_back(m.velocity);
      start.push_back(m.start_time);
      stop.push_back(m.stop_time);
    }
    array("wall_velocity", velocity);
    array("wall_start_time", start);
    array("wall_stop_time", stop);
  }
  void named_numbers(const char* name, const std::vector<std::pair<std::string, double>>& named) {
    std::vector<double> values;
    for (const auto& nv : named) values.push_back(nv.second);
    array(name, values);
    text((std::string(name) + "_names").c_str(), join_lines(named));
  }

 private:
  void attribute(const char* name, hid_t type, hid_t space, const void* value) {
    H5Handle attr(H5Acreate2(g_, name, type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                  std::string("create attribute ") + name);
    h5_check(H5Awrite(attr, type, value), std::string("write attribute ") + name);
  }
  hid_t g_;
};

// Reads what Writer wrote, checking every shape.
class Reader {
 public:
  explicit Reader(hid_t group) : g_(group) {}

  template <class T>
  void array(const char* name, std::vector<T>& v) {
    H5Handle set(H5Dopen2(g_, name, H5P_DEFAULT), H5Dclose, std::string("open dataset ") + name);
    constexpr bool vectors = std::is_same_v<T, Vec3>;
    v.resize(rows_of(set, name, vectors ? 3 : 1));
    const hid_t type = h5_type<T>();
    if (!v.empty())
      h5_check(H5Dread(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), std::string("read ") + name);
  }

  template <class T>
  void scalar(const char* name, T& value) {
    H5Handle attr(H5Aopen(g_, name, H5P_DEFAULT), H5Aclose, std::string("open attribute ") + name);
    if constexpr (std::is_same_v<T, bool>) {
      std::uint8_t b = 0;
      h5_check(H5Aread(attr, H5T_NATIVE_UINT8, &b), std::string("read attribute ") + name);
      value = b != 0;
    } else if constexpr (std::is_same_v<T, Vec3>) {
      H5Handle space(H5Aget_space(attr), H5Sclose, std::string("get the shape of ") + name);
      if (H5Sget_simple_extent_npoints(space) != 3) fail(name, "is not a 3-vector");
      h5_check(H5Aread(attr, H5T_NATIVE_DOUBLE, value.data()), std::string("read attribute ") + name);
    } else {
      h5_check(H5Aread(attr, h5_type<T>(), &value), std::string("read attribute ") + name);
    }
  }
  void text(const char* name, std::string& value) {
    H5Handle attr(H5Aopen(g_, name, H5P_DEFAULT), H5Aclose, std::string("open attribute ") + name);
    H5Handle type(detail::h5_string_type(), H5Tclose, "create a string type");
    char* data = nullptr;
    h5_check(H5Aread(attr, type, &data), std::string("read attribute ") + name);
    value = data ? data : "";
    H5free_memory(data);
  }
  void wall_motion(std::vector<WallMotion>& motion) {
    std::vector<Vec3> velocity;
    std::vector<double> start, stop;
    array("wall_velocity", velocity);
    array("wall_start_time", start);
    array("wall_stop_time", stop);
    if (start.size() != velocity.size() || stop.size() != velocity.size())
      fail("wall motion", "arrays differ in length");
    motion.clear();
    for (std::size_t w = 0; w < velocity.size(); ++w) motion.push_back({velocity[w], start[w], stop[w]});
  }
  void named_numbers(const char* name, std::vector<std::pair<std::string, double>>& named) {
    std::vector<double> values;
    array(name, values);
    std::string names;
    text((std::string(name) + "_names").c_str(), names);
    std::istringstream in(names);
    named.clear();
    for (std::string line; std::getline(in, line);) {
      if (named.size() == values.size()) fail(name, "has more names than values");
      named.emplace_back(line, values[named.size()]);
    }
    if (named.size() != values.size()) fail(name, "has fewer names than values");
  }

 private:
  [[noreturn]] static void fail(const std::string& name, const std::string& what) {
    throw std::runtime_error("HDF5: " + name + " " + what);
  }
  static hsize_t rows_of(hid_t set, const char* name, hsize_t columns) {
    H5Handle space(H5Dget_space(set), H5Sclose, std::string("get the shape of ") + name);
    hsize_t dims[2] = {0, 1};
    if (H5Sget_simple_extent_ndims(space) != (columns > 1 ? 2 : 1)) fail(name, "has the wrong rank");
    H5Sget_simple_extent_dims(space, dims, nullptr);
    if (dims[1] != columns) fail(name, "has the wrong number of columns");
    return dims[0];
  }
  hid_t g_;
};

// Every field of a SimulationState; Io is Writer (S const) or Reader.
template <class Io, class S>
void visit_state(Io& io, S& s) {
  auto& P = s.particles;
  io.array("position", P.position);
  io.array("velocity", P.velocity);
  io.array("angular_velocity", P.angular_velocity);
  io.array("force", P.force);
  io.array("torque", P.torque);
  io.array("radius", P.radius);
  io.array("mass", P.mass);
  io.array("inverse_mass", P.inverse_mass);
  io.array("inverse_inertia", P.inverse_inertia);
  io.array("material", P.material);
  io.array("id", P.id);
  io.scalar("next_id", P.next_id);
  io.array("pair_begin", s.pair_begin);
  io.array("pair_partner", s.pair_partner);
  io.array("pair_spring", s.pair_spring);
  io.array("pair_touching", s.pair_touching);
  io.array("reverse_begin", s.reverse_begin);
  io.array("reverse_pair", s.reverse_pair);
  io.array("wall_begin", s.wall_begin);
  io.array("wall_id", s.wall_id);
  io.array("wall_spring", s.wall_spring);
  io.array("wall_touching", s.wall_touching);
  io.array("position_at_build", s.position_at_build);
  io.array("wall_offset_at_build", s.wall_offset_at_build);
  io.scalar("grid_radius", s.grid_radius);
  io.scalar("rebuilds", s.rebuilds);
  io.scalar("needs_rebuild", s.needs_rebuild);
  io.scalar("prepared", s.prepared);
  io.wall_motion(s.wall_motion);
  io.array("wall_base", s.wall_base);
  io.scalar("time", s.time);
  io.scalar("step", s.step);
  io.scalar("timestep", s.timestep);
  io.scalar("skin", s.skin);
  io.scalar("gravity_initial", s.gravity.initial);
  io.scalar("gravity_tilt_axis", s.gravity.tilt_axis);
  io.scalar("gravity_tilt_rate", s.gravity.tilt_rate);
  io.scalar("gravity_tilt_start", s.gravity.tilt_start);
  io.scalar("gravity_tilt_max", s.gravity.tilt_max);
  io.scalar("max_overlap_ratio", s.max_overlap_ratio);
  io.scalar("removed", s.removed);
}

// One snapshot (StateSnapshot): what SnapshotRecorder keeps and write_result_files uses.
template <class Io, class Snap>
void visit_snapshot(Io& io, Snap& snap) {
  io.array("position", snap.state.position);
  io.array("velocity", snap.state.velocity);
  io.array("angular_velocity", snap.state.angular_velocity);
  io.array("diameter", snap.state.diameter);
  io.array("id", snap.state.id);
  io.array("material", snap.state.material);
  io.array("wall_offsets", snap.wall_offsets);
  io.scalar("time_s", snap.time);
  io.scalar("step", snap.step);
  io.text("stage", snap.stage);
  io.named_numbers("numbers", snap.numbers);
}

std::string snapshot_name(std::size_t k) {
  char name[32];
  std::snprintf(name, sizeof name, "%06zu", k);
  return name;
}

void write_file(const std::string& path, const Checkpoint& c) {
  H5Handle file(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose, "create " + path);
  Writer root(file);
  root.text("format", format_name);
  root.scalar("format_version", checkpoint_format_version);
  root.text("powderbed_version", version());
  root.text("git_revision", git_revision());
  root.text("scene", c.scene);
  {
    H5Handle g = make_group(file, "state");
    Writer w(g);
    visit_state(w, c.state);
  }
  {
    H5Handle g = make_group(file, "counters");
    Writer w(g);
    w.named_numbers("values", c.counters);
  }
  H5Handle snaps = make_group(file, "snapshots");
  Writer(snaps).scalar("next_s", c.snapshot_next);
  for (std::size_t k = 0; k < c.snapshots.size(); ++k) {
    H5Handle g = make_group(snaps, snapshot_name(k));
    Writer w(g);
    visit_snapshot(w, c.snapshots[k]);
  }
  h5_check(H5Fflush(file, H5F_SCOPE_GLOBAL), "flush " + path);
}

Checkpoint read_file(const std::string& path) {
  H5Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, "open " + path);
  Reader root(file);
  std::string format;
  int format_version = 0;
  if (H5Aexists(file, "format") <= 0) throw std::runtime_error("not a powderbed checkpoint");
  root.text("format", format);
  if (format != format_name) throw std::runtime_error("not a powderbed checkpoint (format '" + format + "')");
  root.scalar("format_version", format_version);
  if (format_version != checkpoint_format_version)
    throw std::runtime_error("checkpoint format version " + std::to_string(format_version) +
                             ", this build reads version " + std::to_string(checkpoint_format_version));
  Checkpoint c;
  root.text("git_revision", c.written_by_git_revision);
  root.text("scene", c.scene);
  {
    H5Handle g = open_group(file, "state");
    Reader r(g);
    visit_state(r, c.state);
  }
  {
    H5Handle g = open_group(file, "counters");
    Reader r(g);
    r.named_numbers("values", c.counters);
  }
  H5Handle snaps = open_group(file, "snapshots");
  Reader(snaps).scalar("next_s", c.snapshot_next);
  for (std::size_t k = 0; H5Lexists(snaps, snapshot_name(k).c_str(), H5P_DEFAULT) > 0; ++k) {
    H5Handle g = open_group(snaps, snapshot_name(k));
    Reader r(g);
    StateSnapshot snap;
    visit_snapshot(r, snap);
    snap.state.time_s = snap.time;
    snap.state.step = snap.step;
    c.snapshots.push_back(std::move(snap));
  }
  return c;
}

}  // namespace

double Checkpoint::counter(const std::string& name, double fallback) const {
  for (const auto& [key, value] : counters)
    if (key == name) return value;
  return fallback;
}

void write_checkpoint(const std::string& path, const Checkpoint& checkpoint) {
  detail::h5_silence_errors();
  write_atomically(path, [&](const std::string& temporary) { write_file(temporary, checkpoint); });
}

Checkpoint read_checkpoint(const std::string& path) {
  detail::h5_silence_errors();
  if (std::filesystem::is_directory(path)) throw std::runtime_error(path + ": a folder, not a checkpoint file");
  if (!std::filesystem::is_regular_file(path)) throw std::runtime_error(path + ": no such file");
  // A file HDF5 cannot open is damaged (cut short, overwritten) or of another kind: that is what
  // the reader is told, not the library's words.
  if (H5Fis_hdf5(path.c_str()) <= 0) throw std::runtime_error(path + ": not a checkpoint file (damaged, cut short or of another kind)");
  try {
    return read_file(path);
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    if (what.rfind("HDF5: ", 0) == 0)
      throw std::runtime_error(path + ": a checkpoint file that cannot be read (damaged or cut short)");
    throw std::runtime_error(path + ": " + what);
  }
}

}  // namespace pb::io
