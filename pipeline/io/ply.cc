#include "pipeline/io/ply.h"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <string_view>
#include <vector>

#include "pipeline/io/atomic_file.h"
#include "pipeline/io/file_bytes.h"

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

// PLY's scalar types; the first name of each is the one messages use.
enum class Type { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

struct TypeName {
  std::string_view name;
  Type type;
};
constexpr TypeName kTypeNames[] = {
    {"char", Type::kInt8},   {"uchar", Type::kUint8},   {"short", Type::kInt16},     {"ushort", Type::kUint16},
    {"int", Type::kInt32},   {"uint", Type::kUint32},   {"float", Type::kFloat32},   {"double", Type::kFloat64},
    {"int8", Type::kInt8},   {"uint8", Type::kUint8},   {"int16", Type::kInt16},     {"uint16", Type::kUint16},
    {"int32", Type::kInt32}, {"uint32", Type::kUint32}, {"float32", Type::kFloat32}, {"float64", Type::kFloat64}};

std::optional<Type> ParseType(std::string_view name) {
  for (const TypeName& t : kTypeNames)
    if (t.name == name) return t.type;
  return std::nullopt;
}

std::string NameOf(Type type) {
  for (const TypeName& t : kTypeNames)
    if (t.type == type) return std::string(t.name);
  return "?";
}

int SizeOf(Type type) {
  switch (type) {
    case Type::kInt8:
    case Type::kUint8: return 1;
    case Type::kInt16:
    case Type::kUint16: return 2;
    case Type::kInt32:
    case Type::kUint32:
    case Type::kFloat32: return 4;
    case Type::kFloat64: return 8;
  }
  return 1;
}

bool IsFloat(Type type) { return type == Type::kFloat32 || type == Type::kFloat64; }

// An integer type's values, for checking ascii tokens.
bool InRange(Type type, double v) {
  switch (type) {
    case Type::kInt8: return v >= -128 && v <= 127;
    case Type::kUint8: return v >= 0 && v <= 255;
    case Type::kInt16: return v >= -32768 && v <= 32767;
    case Type::kUint16: return v >= 0 && v <= 65535;
    case Type::kInt32: return v >= -2147483648.0 && v <= 2147483647.0;
    case Type::kUint32: return v >= 0 && v <= 4294967295.0;
    case Type::kFloat32:
    case Type::kFloat64: return true;
  }
  return false;
}

struct Property {
  std::string name;
  Type type = Type::kUint8;   // a scalar's type, or a list's entries' type
  std::optional<Type> count;  // a list: the type of its count
};

struct Element {
  std::string name;
  uint64_t count = 0;
  std::vector<Property> props;
};

enum class Format { kAscii, kLittleEndian, kBigEndian };

struct Header {
  Format format = Format::kAscii;
  std::vector<Element> elements;
  size_t data = 0;   // offset of the first byte after the end_header line
  size_t lines = 0;  // the header's lines (ascii data starts on the next)
};

std::vector<std::string> Words(const std::string& line) {
  std::istringstream in(line);
  return {std::istream_iterator<std::string>(in), std::istream_iterator<std::string>()};
}

// The header lines after "ply": errors are the line's problem, without the
// file and line (the caller adds them).
Expected<Format> ParseFormat(const std::vector<std::string>& w) {
  if (w.size() >= 2 && w[1] == "ascii") return Format::kAscii;
  if (w.size() >= 2 && w[1] == "binary_little_endian") return Format::kLittleEndian;
  if (w.size() >= 2 && w[1] == "binary_big_endian") return Format::kBigEndian;
  return Status::Error("format '" + (w.size() >= 2 ? w[1] : "") +
                       "': expected ascii, binary_little_endian or binary_big_endian");
}

Expected<Element> ParseElement(const std::vector<std::string>& w) {
  Element e;
  if (w.size() != 3) return Status::Error("expected 'element NAME COUNT'");
  e.name = w[1];
  const std::string& n = w[2];
  const auto r = std::from_chars(n.data(), n.data() + n.size(), e.count);
  if (r.ec != std::errc() || r.ptr != n.data() + n.size())
    return Status::Error("element " + e.name + ": count '" + n + "' is not a non-negative integer");
  return e;
}

Expected<Type> ParsePropertyType(const std::string& word) {
  if (std::optional<Type> t = ParseType(word)) return *t;
  return Status::Error("unsupported property type '" + word +
                       "' (expected char, uchar, short, ushort, int, uint, "
                       "float, double or int8 ... float64)");
}

Expected<Property> ParseProperty(const std::vector<std::string>& w) {
  Property p;
  const bool list = w.size() >= 2 && w[1] == "list";
  if (w.size() != (list ? 5u : 3u))
    return Status::Error("expected 'property TYPE NAME' or 'property list COUNT_TYPE TYPE NAME'");
  p.name = w.back();
  Expected<Type> type = ParsePropertyType(w[w.size() - 2]);
  if (!type) return type.status();
  p.type = *type;
  if (list) {
    Expected<Type> count = ParsePropertyType(w[2]);
    if (!count) return count.status();
    if (IsFloat(*count))
      return Status::Error("list " + p.name + ": the count type " + w[2] + " is not an integer type");
    p.count = *count;
  }
  return p;
}

// Applies one header line; the caller adds the file and line to errors.
Status ParseHeaderLine(const std::string& line, Header* h, bool* have_format) {
  const std::vector<std::string> w = Words(line);
  if (w.empty() || w[0] == "comment" || w[0] == "obj_info") return Status::Ok();
  if (w[0] == "format") {
    Expected<Format> f = ParseFormat(w);
    if (!f) return f.status();
    h->format = *f;
    *have_format = true;
  } else if (w[0] == "element") {
    Expected<Element> e = ParseElement(w);
    if (!e) return e.status();
    h->elements.push_back(std::move(*e));
  } else if (w[0] == "property") {
    if (h->elements.empty()) return Status::Error("a property before any element");
    Expected<Property> p = ParseProperty(w);
    if (!p) return p.status();
    h->elements.back().props.push_back(std::move(*p));
  } else {
    return Status::Error("unexpected header line '" + line + "'");
  }
  return Status::Ok();
}

Expected<Header> ParseHeader(const std::string& bytes, const std::string& path) {
  Header h;
  bool have_format = false;
  size_t pos = 0;
  for (size_t line_no = 1;; ++line_no) {
    if (pos >= bytes.size()) return Status::Error(path + ": the PLY header has no end_header line (truncated)");
    const size_t newline = bytes.find('\n', pos);
    const size_t stop = newline == std::string::npos ? bytes.size() : newline;
    std::string line = bytes.substr(pos, stop - pos);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    pos = newline == std::string::npos ? bytes.size() : newline + 1;
    if (line_no == 1) {
      if (line != "ply") return Status::Error(path + ": not a PLY file (the first line is not 'ply')");
      continue;
    }
    if (line == "end_header") {
      if (!have_format) return Status::Error(path + ": the PLY header has no format line");
      h.data = pos;
      h.lines = line_no;
      return h;
    }
    if (Status s = ParseHeaderLine(line, &h, &have_format); !s)
      return Status::Error(path + ":" + std::to_string(line_no) + ": " + s.message());
  }
}

// The fewest bytes a row of e can take: binary, its scalars and list counts
// (lists may be empty); ascii, one character per value.
uint64_t MinRowBytes(const Element& e, Format format) {
  if (format == Format::kAscii) return e.props.size();
  uint64_t bytes = 0;
  for (const Property& p : e.props) bytes += SizeOf(p.count ? *p.count : p.type);
  return bytes;
}

// Every header count against the data that follows, before any is used to
// allocate: a count the file cannot hold is an error.
Status CheckCounts(const Header& h, size_t file_size, const std::string& path) {
  uint64_t left = file_size - h.data;
  for (const Element& e : h.elements) {
    const uint64_t row = MinRowBytes(e, h.format);
    if (row == 0) continue;
    if (e.count > left / row)
      return Status::Error(path + ": the header declares " + std::to_string(e.count) + " " + e.name +
                           " rows of at least " + std::to_string(row) + " bytes, but only " + std::to_string(left) +
                           " bytes of data are left for them (truncated file or wrong count)");
    left -= e.count * row;
  }
  return Status::Ok();
}

// The data section's values in file order. Errors name the row being read.
class Values {
 public:
  virtual ~Values() = default;
  virtual Status BeginRow(const Element& element, uint64_t index) = 0;
  virtual Status Next(Type type, const std::string& property, double* value) = 0;
  virtual Status EndRow() = 0;
  // Where the current row is: "file:line: vertex 3 of 8" or "file: vertex 3 of 8".
  virtual std::string Where() const = 0;

 protected:
  void SetRow(const Element& element, uint64_t index) {
    element_ = &element;
    index_ = index;
  }
  std::string Row() const {
    return element_->name + " " + std::to_string(index_) + " of " + std::to_string(element_->count);
  }
  const Element* element_ = nullptr;
  uint64_t index_ = 0;
};

// Ascii data: one row a line (blank lines skipped), values separated by
// spaces or tabs.
class AsciiValues : public Values {
 public:
  AsciiValues(const std::string& path, std::string_view data, size_t header_lines)
      : path_(path), data_(data), line_(header_lines) {}

  Status BeginRow(const Element& element, uint64_t index) override {
    SetRow(element, index);
    for (;;) {
      if (pos_ >= data_.size())
        return Status::Error(path_ + ":" + std::to_string(line_) + ": the file ends before " + Row() + " (truncated)");
      const size_t newline = data_.find('\n', pos_);
      const size_t stop = newline == std::string_view::npos ? data_.size() : newline;
      row_ = data_.substr(pos_, stop - pos_);
      pos_ = stop + 1;
      ++line_;
      at_ = 0;
      if (row_.find_first_not_of(kSpace) != std::string_view::npos) return Status::Ok();
    }
  }

  Status Next(Type type, const std::string& property, double* value) override {
    const size_t start = row_.find_first_not_of(kSpace, at_);
    if (start == std::string_view::npos)
      return Status::Error(Where() + ": the line ends before property " + property + " (expected " +
                           std::to_string(element_->props.size()) + " properties, lists with their entries)");
    at_ = std::min(row_.find_first_of(kSpace, start), row_.size());
    return Parse(row_.substr(start, at_ - start), type, property, value);
  }

  Status EndRow() override {
    if (row_.find_first_not_of(kSpace, at_) != std::string_view::npos)
      return Status::Error(Where() + ": more values on the line than the header's " +
                           std::to_string(element_->props.size()) + " properties");
    return Status::Ok();
  }

  std::string Where() const override { return path_ + ":" + std::to_string(line_) + ": " + Row(); }

 private:
  static constexpr const char* kSpace = " \t\r";

  Status Parse(std::string_view token, Type type, const std::string& property, double* value) const {
    std::string_view digits = token;
    if (!digits.empty() && digits[0] == '+') digits.remove_prefix(1);
    const auto r = std::from_chars(digits.data(), digits.data() + digits.size(), *value);
    if (r.ec != std::errc() || r.ptr != digits.data() + digits.size())
      return Status::Error(Where() + ": '" + std::string(token) + "' is not a number (property " + property + ")");
    if (!IsFloat(type) && (*value != std::floor(*value) || !InRange(type, *value)))
      return Status::Error(Where() + ": '" + std::string(token) + "' is not a valid " + NameOf(type) + " (property " +
                           property + ")");
    return Status::Ok();
  }

  std::string path_;
  std::string_view data_, row_;
  size_t pos_ = 0, at_ = 0, line_;
};

// Binary data, either byte order, read without assuming the host's.
class BinaryValues : public Values {
 public:
  BinaryValues(const std::string& path, std::string_view data, bool big_endian)
      : path_(path), data_(data), big_endian_(big_endian) {}

  Status BeginRow(const Element& element, uint64_t index) override {
    SetRow(element, index);
    return Status::Ok();
  }

  Status Next(Type type, const std::string& property, double* value) override {
    const size_t n = SizeOf(type);
    if (data_.size() - pos_ < n)
      return Status::Error(Where() + ": the file ends inside property " + property + " (" + NameOf(type) +
                           ", truncated)");
    uint64_t bits = 0;
    for (size_t k = 0; k < n; ++k)
      bits = bits << 8 | static_cast<unsigned char>(data_[pos_ + (big_endian_ ? k : n - 1 - k)]);
    pos_ += n;
    *value = Decode(type, bits);
    return Status::Ok();
  }

  Status EndRow() override { return Status::Ok(); }

  std::string Where() const override { return path_ + ": " + Row(); }

 private:
  static double Decode(Type type, uint64_t bits) {
    switch (type) {
      case Type::kInt8: return static_cast<int8_t>(bits);
      case Type::kInt16: return static_cast<int16_t>(bits);
      case Type::kInt32: return static_cast<int32_t>(bits);
      case Type::kUint8:
      case Type::kUint16:
      case Type::kUint32: return static_cast<double>(bits);
      case Type::kFloat32: return std::bit_cast<float>(static_cast<uint32_t>(bits));
      case Type::kFloat64: return std::bit_cast<double>(bits);
    }
    return 0;
  }

  std::string path_;
  std::string_view data_;
  size_t pos_ = 0;
  bool big_endian_;
};

// One row's values: scalar property k in scalars[k], the kept list's entries
// in list (other lists are read past).
struct Row {
  std::vector<double> scalars;
  std::vector<double> list;
};

Status ReadRow(Values& in, const Element& e, uint64_t index, int keep_list, Row* row) {
  if (Status s = in.BeginRow(e, index); !s) return s;
  for (size_t k = 0; k < e.props.size(); ++k) {
    const Property& p = e.props[k];
    if (!p.count) {
      if (Status s = in.Next(p.type, p.name, &row->scalars[k]); !s) return s;
      continue;
    }
    double n = 0;
    if (Status s = in.Next(*p.count, p.name + " (its count)", &n); !s) return s;
    if (n < 0) return Status::Error(in.Where() + ": list " + p.name + " has a negative count");
    const bool keep = static_cast<int>(k) == keep_list;
    if (keep) row->list.clear();
    for (double j = 0; j < n; ++j) {
      double v = 0;
      if (Status s = in.Next(p.type, p.name, &v); !s) return s;
      if (keep) row->list.push_back(v);
    }
  }
  return in.EndRow();
}

// Which properties the mesh is made of.
struct Layout {
  int vertex_element = -1, face_element = -1;
  int xyz[3] = {-1, -1, -1};
  int rgb[3] = {-1, -1, -1};  // -1: absent
  bool rgb_float[3] = {false, false, false};
  int face_list = -1;
  bool HasColour() const { return rgb[0] >= 0 || rgb[1] >= 0 || rgb[2] >= 0; }
};

Status LayoutVertices(const Element& e, Layout* l) {
  static const char* const kAxes[] = {"x", "y", "z"};
  static const char* const kChannels[] = {"red", "green", "blue"};
  for (size_t k = 0; k < e.props.size(); ++k) {
    const Property& p = e.props[k];
    for (int a = 0; a < 3; ++a) {
      if (p.name == kAxes[a]) {
        if (p.count) return Status::Error("vertex property " + p.name + " is a list (expected a number)");
        l->xyz[a] = static_cast<int>(k);
      }
      if (p.name == kChannels[a]) {
        if (p.count || !(p.type == Type::kUint8 || IsFloat(p.type)))
          return Status::Error("vertex property " + p.name + " is " + (p.count ? "a list" : NameOf(p.type)) +
                               " (expected uchar 0-255 or float 0-1)");
        l->rgb[a] = static_cast<int>(k);
        l->rgb_float[a] = IsFloat(p.type);
      }
    }
  }
  if (l->xyz[0] < 0 || l->xyz[1] < 0 || l->xyz[2] < 0) return Status::Error("vertices need properties x, y and z");
  if (e.count > static_cast<uint64_t>(std::numeric_limits<int>::max()))
    return Status::Error(std::to_string(e.count) + " vertices are more than 32-bit indices address");
  return Status::Ok();
}

Status LayoutFaces(const Element& e, Layout* l) {
  for (size_t k = 0; k < e.props.size(); ++k) {
    const Property& p = e.props[k];
    if (p.name != "vertex_indices" && p.name != "vertex_index") continue;
    if (!p.count || IsFloat(p.type))
      return Status::Error("face property " + p.name + " is " + (p.count ? "a list of " : "") + NameOf(p.type) +
                           " (expected a list of integers)");
    l->face_list = static_cast<int>(k);
    return Status::Ok();
  }
  return Status::Error("the face element has no list property vertex_indices");
}

Expected<Layout> LayoutMesh(const Header& h, const std::string& path) {
  Layout l;
  for (size_t i = 0; i < h.elements.size(); ++i) {
    const std::string& name = h.elements[i].name;
    int* slot = name == "vertex" ? &l.vertex_element : name == "face" ? &l.face_element : nullptr;
    if (slot == nullptr) continue;
    if (*slot >= 0) return Status::Error(path + ": two " + name + " elements");
    *slot = static_cast<int>(i);
  }
  if (l.vertex_element < 0) return Status::Error(path + ": no vertex element");
  if (Status s = LayoutVertices(h.elements[l.vertex_element], &l); !s) return Status::Error(path + ": " + s.message());
  if (l.face_element >= 0)
    if (Status s = LayoutFaces(h.elements[l.face_element], &l); !s) return Status::Error(path + ": " + s.message());
  return l;
}

Status AddVertex(const Row& row, const Layout& l, const Values& in, Mesh* mesh) {
  Eigen::Vector3f p;
  for (int a = 0; a < 3; ++a) {
    const double v = row.scalars[l.xyz[a]];
    if (!(std::abs(v) <= std::numeric_limits<float>::max()))
      return Status::Error(in.Where() + ": a vertex needs finite x y z (found " + std::to_string(v) + ")");
    p[a] = static_cast<float>(v);
  }
  mesh->vertices_mm.push_back(p);
  if (!l.HasColour()) return Status::Ok();
  double sum = 0;
  int channels = 0;
  for (int c = 0; c < 3; ++c) {
    if (l.rgb[c] < 0) continue;
    const double v = row.scalars[l.rgb[c]];
    sum += l.rgb_float[c] ? 255 * v : v;
    ++channels;
  }
  const double grey = sum / channels;
  mesh->grey.push_back(static_cast<uint8_t>(std::lround(grey >= 0 ? std::min(grey, 255.0) : 0.0)));
  return Status::Ok();
}

// A polygon as a fan of triangles, as io::ReadObj splits them.
Status AddFace(const Row& row, int64_t vertex_count, const Values& in, Mesh* mesh) {
  const std::vector<double>& corners = row.list;
  if (corners.size() < 3)
    return Status::Error(in.Where() + ": a face needs at least 3 corners, found " + std::to_string(corners.size()));
  for (const double v : corners)
    if (v < 0 || v >= static_cast<double>(vertex_count))
      return Status::Error(in.Where() + ": corner index " + std::to_string(static_cast<int64_t>(v)) +
                           " is out of range (" + std::to_string(vertex_count) + " vertices)");
  for (size_t k = 1; k + 1 < corners.size(); ++k)
    mesh->faces.emplace_back(static_cast<int>(corners[0]), static_cast<int>(corners[k]),
                             static_cast<int>(corners[k + 1]));
  return Status::Ok();
}

Expected<Mesh> ReadData(const Header& h, const Layout& l, Values& in) {
  const Element& vertices = h.elements[l.vertex_element];
  Mesh mesh;
  mesh.vertices_mm.reserve(vertices.count);
  if (l.HasColour()) mesh.grey.reserve(vertices.count);
  if (l.face_element >= 0) mesh.faces.reserve(h.elements[l.face_element].count);
  Row row;
  for (size_t e = 0; e < h.elements.size(); ++e) {
    const Element& element = h.elements[e];
    // An element without properties has no data, in any format.
    if (element.props.empty()) continue;
    const bool is_vertex = static_cast<int>(e) == l.vertex_element, is_face = static_cast<int>(e) == l.face_element;
    row.scalars.assign(element.props.size(), 0.0);
    for (uint64_t i = 0; i < element.count; ++i) {
      if (Status s = ReadRow(in, element, i, is_face ? l.face_list : -1, &row); !s) return s;
      Status s = is_vertex ? AddVertex(row, l, in, &mesh)
                 : is_face ? AddFace(row, static_cast<int64_t>(vertices.count), in, &mesh)
                           : Status::Ok();
      if (!s) return s;
    }
  }
  return mesh;
}

}  // namespace

Expected<Mesh> ReadPly(const std::string& path) {
  Expected<std::string> bytes = ReadFileBytes(path, "mesh");
  if (!bytes) return bytes.status();
  Expected<Header> header = ParseHeader(*bytes, path);
  if (!header) return header.status();
  if (Status s = CheckCounts(*header, bytes->size(), path); !s) return s;
  Expected<Layout> layout = LayoutMesh(*header, path);
  if (!layout) return layout.status();
  const std::string_view data = std::string_view(*bytes).substr(header->data);
  std::unique_ptr<Values> in;
  if (header->format == Format::kAscii)
    in = std::make_unique<AsciiValues>(path, data, header->lines);
  else
    in = std::make_unique<BinaryValues>(path, data, header->format == Format::kBigEndian);
  return ReadData(*header, *layout, *in);
}

}  // namespace articula::io
