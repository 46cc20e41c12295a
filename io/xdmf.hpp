#pragma once
// XDMF descriptions of particle snapshots, so ParaView (XDMF reader) opens positions, diameters,
// velocities and ids over time straight from the HDF5 result. The .xmf file refers to datasets
// of the HDF5 file by its name relative to the .xmf's folder (keep them side by side). Walls are
// written inline as triangle surfaces, one grid per frame beside the particles' (a moving blade
// moves).
#include <cstddef>
#include <string>
#include <vector>

#include "io/wall_mesh.hpp"

namespace pb::io {

struct XdmfFrame {
  double time = 0.0;        // s
  std::size_t particles = 0;
  std::string group;        // HDF5 group holding position (N x 3), velocity (N x 3), diameter, id
  TriangleMesh walls;       // the walls at this time (inline in the .xmf); empty: no wall grid
};

// The text of a temporal collection of the frames (one Polyvertex grid each).
std::string xdmf_text(const std::string& h5_file_name, const std::vector<XdmfFrame>& frames);

// Writes xdmf_text to PATH through a temporary and a rename.
void write_xdmf(const std::string& path, const std::string& h5_file_name, const std::vector<XdmfFrame>& frames);

}  // namespace pb::io
