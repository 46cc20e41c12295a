#pragma once
// XDMF descriptions of particle snapshots, so ParaView opens positions, diameters, velocities and
// ids over time straight from the HDF5 result, with its default Xdmf3 reader and with the legacy
// XDMF (Xdmf2) reader alike. The .xmf file refers to datasets of the HDF5 file by its name
// relative to the .xmf's folder (keep them side by side). Walls are written inline as triangle
// surfaces, one grid per frame beside the particles' (a moving blade moves).
//
// Each frame's particles are a Polyvertex topology of one vertex per cell. The Xdmf3 reader makes
// cells only from an explicit connectivity, so every frame has one: the first N entries of the
// HDF5 file's kXdmfConnectivity dataset (0, 1, ..., M - 1, int64, M at least every frame's N),
// selected by a HyperSlab DataItem. One index dataset per file serves every frame, so neither
// the .xmf (inline indices) nor the HDF5 file (an index dataset per frame) grows with the
// number of frames times particles.
#include <cstddef>
#include <string>
#include <vector>

#include "io/wall_mesh.hpp"

namespace pb::io {

// The connectivity dataset: 0, 1, ..., M - 1 (int64) at the HDF5 file's root.
inline constexpr const char* kXdmfConnectivity = "/xdmf_connectivity";

struct XdmfFrame {
  double time = 0.0;        // s
  std::size_t particles = 0;
  std::string group;        // HDF5 group holding position (N x 3), velocity (N x 3), diameter, id
  TriangleMesh walls;       // the walls at this time (inline in the .xmf); empty: no wall grid
};

// The text of a temporal collection of the frames (one Polyvertex grid each). CONNECTIVITY_LENGTH
// is M, the length of the file's kXdmfConnectivity dataset; throws std::invalid_argument if a
// frame has more particles.
std::string xdmf_text(const std::string& h5_file_name, const std::vector<XdmfFrame>& frames,
                      std::size_t connectivity_length);

// Writes xdmf_text to PATH through a temporary and a rename.
void write_xdmf(const std::string& path, const std::string& h5_file_name, const std::vector<XdmfFrame>& frames,
                std::size_t connectivity_length);

}  // namespace pb::io
