// The XDMF 3 sidecar. Layout: the header comment of xdmf.hpp and docs/FORMAT.md ("Exports").
#include "mesh/io/xdmf.hpp"

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace nefem::io {
namespace {

namespace fs = std::filesystem;

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

/// One <DataItem>: HDF reference `ref:/dataset`, or inline XML values.
class Items {
 public:
  explicit Items(std::string ref) : ref_(std::move(ref)) {}
  std::string hdf(const std::string& indent, const std::string& dims, const char* type, int precision,
                  const std::string& dataset) const {
    return indent + "<DataItem Dimensions=\"" + dims + "\" NumberType=\"" + type + "\" Precision=\"" +
           std::to_string(precision) + "\" Format=\"HDF\">" + ref_ + ":" + dataset + "</DataItem>\n";
  }
  static std::string xml_ints(const std::string& indent, const std::vector<int>& v) {
    std::string s = indent + "<DataItem Dimensions=\"" + std::to_string(v.size()) +
                    "\" NumberType=\"Int\" Precision=\"4\" Format=\"XML\">";
    for (size_t i = 0; i < v.size(); ++i) {
      if (i % 20 == 0) s += "\n" + indent + "  ";
      else s += ' ';
      s += std::to_string(v[i]);
    }
    return s + "\n" + indent + "</DataItem>\n";
  }

 private:
  std::string ref_;
};

}  // namespace

std::string xdmf_path_for(const std::string& h5_path) {
  std::string base = h5_path;
  if (ends_with(base, ".nefem.h5")) base.resize(base.size() - 9);
  else if (ends_with(base, ".h5")) base.resize(base.size() - 3);
  return base + ".xdmf";
}

AtomicFile stage_xdmf(const NefemFile& f, const std::string& h5_path,
                      const std::string& xdmf_path) {
  const std::string out_path = xdmf_path.empty() ? xdmf_path_for(h5_path) : xdmf_path;
  validate(f, out_path, ErrorKind::Internal);

  // The .h5 relative to the sidecar's folder.
  std::error_code ec;
  const fs::path h5 = fs::absolute(h5_path, ec).lexically_normal();
  const fs::path dir = fs::absolute(out_path, ec).lexically_normal().parent_path();
  fs::path rel = h5.lexically_relative(dir);
  if (rel.empty()) rel = h5;
  const std::string ref = rel.generic_string();
  if (ref.find(':') != std::string::npos)
    throw Error(ErrorKind::BadUsage, out_path + ": cannot reference \"" + ref +
                                         "\" from XDMF, which separates file and dataset by ':'; "
                                         "choose an output name without ':'");
  const Items items(xml_escape(ref));

  const surface::BoundaryMesh& b = f.mesh.boundary;
  const std::string N = std::to_string(b.nodes.size()), T = std::to_string(f.mesh.tets.size()),
                    F = std::to_string(b.faces.size());
  const std::string in2 = "    ", in3 = "      ", in4 = "        ";
  const std::string geometry = in3 + "<Geometry GeometryType=\"XYZ\">\n" +
                               items.hdf(in4, N + " 3", "Float", 8, "/mesh/nodes") + in3 + "</Geometry>\n";
  const std::string node_on = in3 + "<Attribute Name=\"node_on\" AttributeType=\"Scalar\" Center=\"Node\">\n" +
                              items.hdf(in4, N, "Char", 1, "/mesh/node_class/on") + in3 + "</Attribute>\n";

  std::string x;
  x += "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n";
  x += "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n";
  x += "<!-- nefem: the straight mesh of " + xml_escape(ref) + " (docs/FORMAT.md, Exports) -->\n";
  x += "<Xdmf Version=\"3.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n";
  x += "  <Domain>\n";
  if (!f.mesh.tets.empty()) {
    x += in2 + "<Grid Name=\"volume\" GridType=\"Uniform\">\n";
    x += in3 + "<Topology TopologyType=\"Tetrahedron\" NumberOfElements=\"" + T + "\" NodesPerElement=\"4\">\n";
    x += items.hdf(in4, T + " 4", "Int", 4, "/mesh/tets");
    x += in3 + "</Topology>\n";
    x += geometry;
    x += in3 + "<Attribute Name=\"tet_kind\" AttributeType=\"Scalar\" Center=\"Cell\">\n";
    x += items.hdf(in4, T, "Char", 1, "/mesh/tet_kinds");
    x += in3 + "</Attribute>\n";
    x += node_on;
    x += in2 + "</Grid>\n";
  }
  if (!b.faces.empty()) {
    x += in2 + "<Grid Name=\"boundary\" GridType=\"Uniform\">\n";
    x += in3 + "<Topology TopologyType=\"Triangle\" NumberOfElements=\"" + F + "\" NodesPerElement=\"3\">\n";
    x += items.hdf(in4, F + " 3", "Int", 4, "/boundary/faces");
    x += in3 + "</Topology>\n";
    x += geometry;
    x += in3 + "<Attribute Name=\"cad_face\" AttributeType=\"Scalar\" Center=\"Cell\">\n";
    bool one_cell_each = true;
    std::vector<int> first;
    first.reserve(b.faces.size());
    for (const surface::BoundaryFace& bf : b.faces) {
      one_cell_each = one_cell_each && bf.cells.size() == 1;
      first.push_back(bf.cells.front().face);
    }
    x += one_cell_each ? items.hdf(in4, F, "Int", 4, "/boundary/cells/face") : Items::xml_ints(in4, first);
    x += in3 + "</Attribute>\n";
    x += node_on;
    x += in2 + "</Grid>\n";
  }
  x += "  </Domain>\n";
  x += "</Xdmf>\n";
  AtomicFile out(out_path);
  out.open();
  out.write(x);
  return out;
}

std::string write_xdmf(const NefemFile& f, const std::string& h5_path,
                       const std::string& xdmf_path) {
  AtomicFile out = stage_xdmf(f, h5_path, xdmf_path);
  out.commit();
  return out.path();
}

}  // namespace nefem::io
