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

}  // namespace

std::string xdmf_text(const std::string& h5, const std::vector<XdmfFrame>& frames) {
  std::ostringstream out;
  out.precision(17);
  out << "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n<Xdmf Version=\"3.0\">\n  <Domain>\n"
      << "    <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const XdmfFrame& f : frames) {
    const std::string g = f.group.empty() || f.group.back() != '/' ? f.group + "/" : f.group;
    out << "      <Grid Name=\"" << g << "\" GridType=\"Uniform\">\n"
        << "        <Time Value=\"" << f.time << "\"/>\n"
        << "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << f.particles << "\"/>\n"
        << "        <Geometry GeometryType=\"XYZ\">\n";
    data_item(out, h5, g + "position", f.particles, 3, "Float", 8);
    out << "        </Geometry>\n";
    attribute(out, "diameter_m", "Scalar", h5, g + "diameter", f.particles, 1, "Float", 8);
    attribute(out, "velocity_m_s", "Vector", h5, g + "velocity", f.particles, 3, "Float", 8);
    attribute(out, "id", "Scalar", h5, g + "id", f.particles, 1, "Int", 8);
    out << "      </Grid>\n";
  }
  out << "    </Grid>\n  </Domain>\n</Xdmf>\n";
  return out.str();
}

void write_xdmf(const std::string& path, const std::string& h5_file_name, const std::vector<XdmfFrame>& frames) {
  const std::string text = xdmf_text(h5_file_name, frames);
  write_atomically(path, [&text](const std::string& tmp) {
    std::ofstream out(tmp);
    out << text;
    out.close();
    if (!out) throw std::runtime_error("cannot write " + tmp);
  });
}

}  // namespace pb::io
