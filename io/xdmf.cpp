#include "io/xdmf.hpp"

#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "io/atomic_file.hpp"

namespace pb::io {

namespace {

void data_item(std::ostringstream& out, const std::string& h5, const std::string& dataset, std::size_t n,
               int columns, const char* number_type, int precision) {
  out << "          <DataItem Dimensions=\"" << n;
  if (columns > 1) out << " " << columns;
  out << "\" NumberType=\"" << number_type << "\" Precision=\"" << precision << "\" Format=\"HDF\">" << h5
      << ":" << dataset << "</DataItem>\n";
}

void attribute(std::ostringstream& out, const char* name, const char* type, const std::string& h5,
               const std::string& dataset, std::size_t n, int columns, const char* number_type, int precision) {
  out << "        <Attribute Name=\"" << name << "\" AttributeType=\"" << type << "\" Center=\"Node\">\n";
  data_item(out, h5, dataset, n, columns, number_type, precision);
  out << "        </Attribute>\n";
}

// The Polyvertex topology of N particles: entries 0..N-1 of the file's connectivity dataset.
void polyvertex(std::ostringstream& out, const std::string& h5, std::size_t n, std::size_t connectivity_length) {
  out << "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n << "\" NodesPerElement=\"1\">\n"
      << "          <DataItem ItemType=\"HyperSlab\" Dimensions=\"" << n << "\" Type=\"HyperSlab\">\n"
      << "            <DataItem Dimensions=\"3 1\" NumberType=\"Int\" Precision=\"8\" Format=\"XML\">0 1 " << n
      << "</DataItem>\n"
      << "            <DataItem Dimensions=\"" << connectivity_length
      << "\" NumberType=\"Int\" Precision=\"8\" Format=\"HDF\">" << h5 << ":" << kXdmfConnectivity
      << "</DataItem>\n"
      << "          </DataItem>\n"
      << "        </Topology>\n";
}

void wall_grid(std::ostringstream& out, const TriangleMesh& m) {
  const std::size_t t = m.triangles.size(), v = m.vertices.size();
  out << "        <Grid Name=\"walls\" GridType=\"Uniform\">\n"
      << "          <Topology TopologyType=\"Triangle\" NumberOfElements=\"" << t << "\">\n"
      << "            <DataItem Dimensions=\"" << t << " 3\" NumberType=\"Int\" Precision=\"8\" Format=\"XML\">";
  for (const auto& tri : m.triangles) out << tri[0] << " " << tri[1] << " " << tri[2] << " ";
  out << "</DataItem>\n          </Topology>\n          <Geometry GeometryType=\"XYZ\">\n"
      << "            <DataItem Dimensions=\"" << v << " 3\" NumberType=\"Float\" Precision=\"8\" Format=\"XML\">";
  for (const Vec3& x : m.vertices) out << x.x() << " " << x.y() << " " << x.z() << " ";
  out << "</DataItem>\n          </Geometry>\n"
      << "          <Attribute Name=\"wall\" AttributeType=\"Scalar\" Center=\"Cell\">\n"
      << "            <DataItem Dimensions=\"" << t << "\" NumberType=\"Int\" Precision=\"8\" Format=\"XML\">";
  for (std::int64_t w : m.wall) out << w << " ";
  out << "</DataItem>\n          </Attribute>\n        </Grid>\n";
}

}  // namespace

std::string xdmf_text(const std::string& h5, const std::vector<XdmfFrame>& frames,
                      std::size_t connectivity_length) {
  std::ostringstream out;
  out.precision(17);
  out << "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n<Xdmf Version=\"3.0\">\n  <Domain>\n"
      << "    <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const XdmfFrame& f : frames) {
    if (f.particles > connectivity_length)
      throw std::invalid_argument("xdmf: frame " + f.group + " has " + std::to_string(f.particles) +
                                  " particles, the connectivity dataset only " +
                                  std::to_string(connectivity_length));
    const std::string g = f.group.empty() || f.group.back() != '/' ? f.group + "/" : f.group;
    const bool walls = !f.walls.triangles.empty();
    if (walls)
      out << "      <Grid Name=\"" << g << "\" GridType=\"Collection\" CollectionType=\"Spatial\">\n"
          << "        <Time Value=\"" << f.time << "\"/>\n";
    out << "      <Grid Name=\"" << (walls ? std::string("particles") : g) << "\" GridType=\"Uniform\">\n";
    if (!walls) out << "        <Time Value=\"" << f.time << "\"/>\n";
    polyvertex(out, h5, f.particles, connectivity_length);
    out << "        <Geometry GeometryType=\"XYZ\">\n";
    data_item(out, h5, g + "position", f.particles, 3, "Float", 8);
    out << "        </Geometry>\n";
    attribute(out, "diameter_m", "Scalar", h5, g + "diameter", f.particles, 1, "Float", 8);
    attribute(out, "velocity_m_s", "Vector", h5, g + "velocity", f.particles, 3, "Float", 8);
    attribute(out, "id", "Scalar", h5, g + "id", f.particles, 1, "Int", 8);
    out << "      </Grid>\n";
    if (walls) {
      wall_grid(out, f.walls);
      out << "      </Grid>\n";
    }
  }
  out << "    </Grid>\n  </Domain>\n</Xdmf>\n";
  return out.str();
}

void write_xdmf(const std::string& path, const std::string& h5_file_name, const std::vector<XdmfFrame>& frames,
                std::size_t connectivity_length) {
  const std::string text = xdmf_text(h5_file_name, frames, connectivity_length);
  write_atomically(path, [&text](const std::string& tmp) {
    std::ofstream out(tmp);
    out << text;
    out.close();
    if (!out) throw std::runtime_error("cannot write " + tmp);
  });
}

}  // namespace pb::io
