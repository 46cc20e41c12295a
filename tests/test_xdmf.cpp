// The XDMF description of a result file (io/xdmf.hpp): every dataset it names exists in the HDF5
// file with the dimensions it states, frame by frame, the times are the snapshots' times, and
// each frame's Polyvertex topology has its connectivity (the first N entries of the file's
// 0..M-1 index dataset), which the Xdmf3 reader needs to make cells of the particles.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>

#include "io/snapshot_file.hpp"
#include "io/xdmf.hpp"

namespace fs = std::filesystem;

namespace {

pb::io::ParticleState state_of(std::size_t n, double t) {
  pb::io::ParticleState s;
  for (std::size_t i = 0; i < n; ++i) {
    s.position.emplace_back(1e-6 * i, 2e-6 * i, 3e-6 * i);
    s.velocity.emplace_back(0.0, 0.0, -0.1 * i);
    s.angular_velocity.emplace_back(0.0, 0.0, 0.0);
    s.diameter.push_back(25e-6);
    s.id.push_back(static_cast<std::int64_t>(i));
    s.material.push_back(0);
  }
  s.time_s = t;
  return s;
}

// The int64 values of DATASET in FILE; empty if it does not exist.
std::vector<std::int64_t> int64_values(const std::string& file, const std::string& dataset) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return {};
  std::vector<std::int64_t> values;
  const hid_t d = H5Dopen2(f, dataset.c_str(), H5P_DEFAULT);
  if (d >= 0) {
    const hid_t space = H5Dget_space(d);
    values.resize(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
    if (!values.empty()) H5Dread(d, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
    H5Sclose(space);
    H5Dclose(d);
  }
  H5Fclose(f);
  return values;
}

// Rank and dimensions of DATASET in FILE; rank 0 if it does not exist.
std::vector<hsize_t> dimensions(const std::string& file, const std::string& dataset) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return {};
  std::vector<hsize_t> dims;
  const hid_t d = H5Dopen2(f, dataset.c_str(), H5P_DEFAULT);
  if (d >= 0) {
    const hid_t space = H5Dget_space(d);
    dims.resize(H5Sget_simple_extent_ndims(space));
    H5Sget_simple_extent_dims(space, dims.data(), nullptr);
    H5Sclose(space);
    H5Dclose(d);
  }
  H5Fclose(f);
  return dims;
}

TEST(Xdmf, EveryReferencedDatasetExistsWithTheStatedDimensions) {
  const fs::path dir = fs::temp_directory_path() / ("powderbed-test-xdmf-" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string h5 = (dir / "result.h5").string();
  std::vector<pb::io::StateSnapshot> snaps(2);
  snaps[0].time = 0.001;
  snaps[0].state = state_of(5, 0.001);
  snaps[1].time = 0.002;
  snaps[1].state = state_of(4, 0.002);  // a particle left
  pb::io::write_state_with_snapshots(h5, state_of(3, 0.003), snaps, 0.001, {});
  // Walls on the last frame: a box (12 triangles) moved by its offset and a plane (2).
  pb::Wall box;
  box.shape = pb::WallShape::box;
  box.box_min = pb::Vec3(0, 0, 0);
  box.box_max = pb::Vec3(1e-4, 1e-4, 1e-4);
  pb::Wall floor;  // z = 0, normal +z
  pb::Domain domain;
  domain.max = pb::Vec3(1e-3, 1e-3, 1e-3);
  const pb::io::TriangleMesh walls = pb::io::wall_mesh({box, floor}, {pb::Vec3(5e-4, 0, 0)}, domain);
  ASSERT_EQ(walls.triangles.size(), 14u);
  double box_x_min = 1.0;
  for (std::size_t t = 0; t < 12; ++t)
    for (auto v : walls.triangles[t]) box_x_min = std::min(box_x_min, walls.vertices[v].x());
  EXPECT_DOUBLE_EQ(box_x_min, 5e-4);  // displaced by its offset
  for (std::size_t t = 12; t < 14; ++t)
    for (auto v : walls.triangles[t]) EXPECT_EQ(walls.vertices[v].z(), 0.0);
  pb::io::write_xdmf((dir / "result.xmf").string(), "result.h5",
                     {{0.001, 5, "/snapshots/000000", {}}, {0.002, 4, "/snapshots/000001", {}},
                      {0.003, 3, "/particles", walls}},
                     5);  // the most particles of any frame: the connectivity dataset's length
  std::stringstream text;
  text << std::ifstream(dir / "result.xmf").rdbuf();
  const std::string xml = text.str();

  const std::regex item(R"re(<DataItem Dimensions="(\d+)(?: (\d+))?"[^>]*>result\.h5:([^<]+)</DataItem>)re");
  std::size_t items = 0;
  for (auto it = std::sregex_iterator(xml.begin(), xml.end(), item); it != std::sregex_iterator(); ++it, ++items) {
    const auto dims = dimensions(h5, (*it)[3]);
    ASSERT_FALSE(dims.empty()) << (*it)[3];
    EXPECT_EQ(dims[0], std::stoul((*it)[1])) << (*it)[3];
    if ((*it)[2].matched) {
      ASSERT_EQ(dims.size(), 2u) << (*it)[3];
      EXPECT_EQ(dims[1], std::stoul((*it)[2])) << (*it)[3];
    } else {
      EXPECT_EQ(dims.size(), 1u) << (*it)[3];
    }
  }
  EXPECT_EQ(items, 3u * 5u);  // connectivity, position, diameter, velocity, id per frame (walls inline)

  // Each frame's topology: N Polyvertex cells of one vertex each, the HyperSlab of the first N
  // entries (start 0, stride 1, count N) of the connectivity dataset, stated with its full length.
  const std::regex topology(
      R"re(<Topology TopologyType="Polyvertex" NumberOfElements="(\d+)" NodesPerElement="1">\s*)re"
      R"re(<DataItem ItemType="HyperSlab" Dimensions="(\d+)" Type="HyperSlab">\s*)re"
      R"re(<DataItem Dimensions="3 1" NumberType="Int" Precision="8" Format="XML">0 1 (\d+)</DataItem>\s*)re"
      R"re(<DataItem Dimensions="(\d+)" NumberType="Int" Precision="8" Format="HDF">result\.h5:([^<]+)</DataItem>\s*)re"
      R"re(</DataItem>\s*</Topology>)re");
  std::vector<std::size_t> cells;
  for (auto it = std::sregex_iterator(xml.begin(), xml.end(), topology); it != std::sregex_iterator(); ++it) {
    const std::size_t n = std::stoul((*it)[1]);
    cells.push_back(n);
    EXPECT_EQ(std::stoul((*it)[2]), n);
    EXPECT_EQ(std::stoul((*it)[3]), n);
    EXPECT_EQ(std::stoul((*it)[4]), 5u);
    EXPECT_EQ((*it)[5], pb::io::kXdmfConnectivity);
  }
  EXPECT_EQ(cells, (std::vector<std::size_t>{5, 4, 3}));  // every frame's own particle count
  std::size_t polyvertex = 0;
  for (std::size_t at = xml.find("\"Polyvertex\""); at != std::string::npos; at = xml.find("\"Polyvertex\"", at + 1))
    ++polyvertex;
  EXPECT_EQ(polyvertex, cells.size());  // none without its connectivity
  // The dataset: 0..M-1, M the most particles of the final state and the snapshots.
  EXPECT_EQ(int64_values(h5, pb::io::kXdmfConnectivity), (std::vector<std::int64_t>{0, 1, 2, 3, 4}));
  const std::regex time(R"re(<Time Value="([^"]+)"/>)re");
  std::vector<double> times;
  for (auto it = std::sregex_iterator(xml.begin(), xml.end(), time); it != std::sregex_iterator(); ++it)
    times.push_back(std::stod((*it)[1]));
  EXPECT_EQ(times, (std::vector<double>{0.001, 0.002, 0.003}));
  EXPECT_NE(xml.find(R"(<Topology TopologyType="Triangle" NumberOfElements="14">)"), std::string::npos);
  EXPECT_NE(xml.find(R"(<DataItem Dimensions="12 3" NumberType="Float" Precision="8" Format="XML">)"),
            std::string::npos);  // 8 box corners + 4 plane corners, inline
  fs::remove_all(dir);
}

TEST(Xdmf, AFrameWithMoreParticlesThanTheConnectivityIsRefused) {
  EXPECT_THROW(pb::io::xdmf_text("result.h5", {{0.0, 4, "/particles", {}}}, 3), std::invalid_argument);
  EXPECT_NO_THROW(pb::io::xdmf_text("result.h5", {{0.0, 3, "/particles", {}}}, 3));
}

}  // namespace
