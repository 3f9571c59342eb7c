#include "pipeline/io/ply.h"

#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

#include "pipeline/io/atomic_file.h"

namespace articula::io {

std::string EncodePly(const Mesh& mesh) {
  const int64_t nv = mesh.VertexCount(), nf = mesh.FaceCount();
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\ncomment articula grid mesh, mm, camera coordinates\n"
         << "element vertex " << nv << "\nproperty float x\nproperty float y\nproperty float z\n"
         << "property uchar red\nproperty uchar green\nproperty uchar blue\n"
         << "element face " << nf << "\nproperty list uchar int vertex_indices\nend_header\n";
  std::string bytes = header.str();
  size_t at = bytes.size();
  bytes.resize(at + nv * 15 + nf * 13);
  char* out = bytes.data() + at;
  for (int64_t i = 0; i < nv; ++i) {
    std::memcpy(out, mesh.vertices_mm[i].data(), 12);
    const uint8_t g = mesh.grey.empty() ? 200 : mesh.grey[i];
    out[12] = out[13] = out[14] = static_cast<char>(g);
    out += 15;
  }
  for (int64_t i = 0; i < nf; ++i) {
    out[0] = 3;
    std::memcpy(out + 1, mesh.faces[i].data(), 12);
    out += 13;
  }
  return bytes;
}

Status WritePly(const Mesh& mesh, const std::string& path) { return WriteFileAtomically(path, EncodePly(mesh)); }

namespace {

int TypeSize(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

}  // namespace

Expected<Mesh> ReadPly(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::Error(path + ": cannot open mesh");
  std::string line;
  if (!std::getline(in, line) || line != "ply") return Status::Error(path + ": not a PLY file");
  struct Prop { std::string name, type, count_type; };
  struct Element { std::string name; int64_t count = 0; std::vector<Prop> props; };
  std::vector<Element> elements;
  bool binary_le = false;
  while (std::getline(in, line) && line != "end_header") {
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "format") {
      std::string f;
      ls >> f;
      binary_le = f == "binary_little_endian";
    } else if (key == "element") {
      Element e;
      ls >> e.name >> e.count;
      elements.push_back(e);
    } else if (key == "property" && !elements.empty()) {
      Prop p;
      ls >> p.type;
      if (p.type == "list") ls >> p.count_type >> p.type;
      ls >> p.name;
      elements.back().props.push_back(p);
    }
  }
  if (!binary_le) return Status::Error(path + ": only binary_little_endian PLY is supported");
  Mesh mesh;
  for (const Element& e : elements) {
    if (e.name == "vertex") {
      int stride = 0, ox = -1, oy = -1, oz = -1, og = -1;
      for (const Prop& p : e.props) {
        if (!p.count_type.empty() || TypeSize(p.type) == 0) return Status::Error(path + ": unsupported vertex property");
        if (p.name == "x" && TypeSize(p.type) == 4) ox = stride;
        if (p.name == "y" && TypeSize(p.type) == 4) oy = stride;
        if (p.name == "z" && TypeSize(p.type) == 4) oz = stride;
        if (p.name == "red" && TypeSize(p.type) == 1) og = stride;
        stride += TypeSize(p.type);
      }
      if (ox < 0 || oy < 0 || oz < 0) return Status::Error(path + ": vertices need float x y z");
      std::vector<char> buf(e.count * stride);
      if (!in.read(buf.data(), static_cast<std::streamsize>(buf.size()))) return Status::Error(path + ": truncated vertices");
      mesh.vertices_mm.resize(e.count);
      mesh.grey.resize(e.count);
      for (int64_t i = 0; i < e.count; ++i) {
        const char* r = buf.data() + i * stride;
        std::memcpy(&mesh.vertices_mm[i][0], r + ox, 4);
        std::memcpy(&mesh.vertices_mm[i][1], r + oy, 4);
        std::memcpy(&mesh.vertices_mm[i][2], r + oz, 4);
        mesh.grey[i] = og >= 0 ? static_cast<uint8_t>(r[og]) : 0;
      }
    } else if (e.name == "face") {
      if (e.props.size() != 1 || e.props[0].count_type.empty()) return Status::Error(path + ": faces need one list property");
      const int cs = TypeSize(e.props[0].count_type), is = TypeSize(e.props[0].type);
      if (cs != 1 || is != 4) return Status::Error(path + ": faces need list uchar int");
      mesh.faces.resize(e.count);
      for (int64_t i = 0; i < e.count; ++i) {
        unsigned char n = 0;
        in.read(reinterpret_cast<char*>(&n), 1);
        if (!in || n != 3) return Status::Error(path + ": face " + std::to_string(i) + " is not a triangle or is truncated");
        if (!in.read(reinterpret_cast<char*>(mesh.faces[i].data()), 12)) return Status::Error(path + ": truncated faces");
      }
    } else {
      return Status::Error(path + ": unsupported element '" + e.name + "'");
    }
  }
  return mesh;
}

}  // namespace articula::io
