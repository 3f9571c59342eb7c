#include "pipeline/io/gltf_read.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <optional>
#include <set>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "pipeline/io/file_bytes.h"

namespace articula::io {

namespace {

using nlohmann::json;

constexpr uint32_t kGlbMagic = 0x46546C67;   // "glTF"
constexpr uint32_t kChunkJson = 0x4E4F534A;  // "JSON"
constexpr uint32_t kChunkBin = 0x004E4942;   // "BIN\0"
constexpr uint64_t kByte = 5120, kUnsignedByte = 5121, kShort = 5122, kUnsignedShort = 5123, kUnsignedInt = 5125,
                   kFloat = 5126;
constexpr uint64_t kTriangles = 4;

std::string Str(uint64_t v) { return std::to_string(v); }

// Little-endian, whatever the host's byte order.
uint32_t U32(const unsigned char* p) {
  return static_cast<uint32_t>(p[0]) | static_cast<uint32_t>(p[1]) << 8 | static_cast<uint32_t>(p[2]) << 16 |
         static_cast<uint32_t>(p[3]) << 24;
}

const unsigned char* Bytes(std::string_view s) { return reinterpret_cast<const unsigned char*>(s.data()); }

// ---- The container: header and chunks, each bounded by the file.

struct Glb {
  std::string_view json;
  std::optional<std::string_view> bin;
};

Expected<Glb> SplitGlb(std::string_view file, const std::string& path) {
  const auto fail = [&](const std::string& what) { return Status::Error(path + ": " + what); };
  if (file.size() < 4 || U32(Bytes(file)) != kGlbMagic)
    return fail("not a binary glTF file (.glb): it does not start with 'glTF'");
  if (file.size() < 12) return fail("truncated: " + Str(file.size()) + " bytes, shorter than the 12-byte GLB header");
  const uint32_t version = U32(Bytes(file) + 4), length = U32(Bytes(file) + 8);
  if (version != 2) return fail("GLB version " + Str(version) + ", expected 2 (glTF 2.0)");
  if (length > file.size())
    return fail("truncated: the header says " + Str(length) + " bytes, the file has " + Str(file.size()));
  if (length < file.size())
    return fail("the header says " + Str(length) + " bytes, but the file has " + Str(file.size()));
  Glb glb;
  size_t pos = 12;
  for (int chunk = 0; pos < file.size(); ++chunk) {
    if (file.size() - pos < 8) return fail("truncated: chunk " + std::to_string(chunk) + "'s 8-byte header is cut off");
    const uint32_t size = U32(Bytes(file) + pos), type = U32(Bytes(file) + pos + 4);
    if (size > file.size() - pos - 8)
      return fail("truncated: chunk " + std::to_string(chunk) + " says " + Str(size) + " bytes, " +
                  Str(file.size() - pos - 8) + " are left");
    const std::string_view data = file.substr(pos + 8, size);
    pos += 8 + static_cast<size_t>(size);
    if (chunk == 0 && type != kChunkJson) return fail("the first chunk is not the JSON chunk");
    if (chunk == 0) glb.json = data;
    if (chunk == 1 && type == kChunkBin) glb.bin = data;  // later or unknown chunks are not glTF's: skipped
  }
  if (pos == 12) return fail("truncated: no JSON chunk after the header");
  return glb;
}

// ---- JSON access that never throws: a missing or mistyped member is an error value.

const json* Find(const json& object, const char* key) {
  if (!object.is_object()) return nullptr;
  const auto it = object.find(key);
  return it == object.end() ? nullptr : &*it;
}

// A non-negative integer member (an index, count or offset); fallback when absent.
Expected<uint64_t> Unsigned(const json& object, const char* key, const std::string& where,
                            std::optional<uint64_t> fallback = std::nullopt) {
  const json* v = Find(object, key);
  if (v == nullptr) {
    if (fallback) return *fallback;
    return Status::Error(where + " has no " + key);
  }
  if (!v->is_number_unsigned()) return Status::Error(where + "." + key + " is not a non-negative integer");
  return v->get<uint64_t>();
}

// Element i of a top-level array ("accessors", "nodes", ...), an object.
Expected<const json*> Item(const json& doc, const char* array, uint64_t i, const std::string& where) {
  const std::string name = std::string(array) + "[" + Str(i) + "]";
  const json* items = Find(doc, array);
  if (items == nullptr || !items->is_array() || i >= items->size())
    return Status::Error(where + " refers to " + name + ", which does not exist");
  const json& item = (*items)[static_cast<size_t>(i)];
  if (!item.is_object()) return Status::Error(name + " is not a JSON object");
  return &item;
}

// A member that is an array of n numbers (a node's matrix, rotation, ...).
Expected<std::vector<double>> Numbers(const json& object, const char* key, size_t n, const std::string& where) {
  const json* v = Find(object, key);
  if (v == nullptr || !v->is_array() || v->size() != n)
    return Status::Error(where + "." + key + " is not " + Str(n) + " numbers");
  std::vector<double> out;
  for (const json& x : *v) {
    if (!x.is_number()) return Status::Error(where + "." + key + " is not " + Str(n) + " numbers");
    out.push_back(x.get<double>());
  }
  return out;
}

// ---- Accessors: typed elements in the BIN chunk.

int ComponentSize(uint64_t component_type) {
  switch (component_type) {
    case kByte:
    case kUnsignedByte: return 1;
    case kShort:
    case kUnsignedShort: return 2;
    case kUnsignedInt:
    case kFloat: return 4;
    default: return 0;
  }
}

std::string ComponentName(uint64_t component_type) {
  switch (component_type) {
    case kByte: return "BYTE";
    case kUnsignedByte: return "UNSIGNED_BYTE";
    case kShort: return "SHORT";
    case kUnsignedShort: return "UNSIGNED_SHORT";
    case kUnsignedInt: return "UNSIGNED_INT";
    case kFloat: return "FLOAT";
    default: return "component type " + Str(component_type);
  }
}

int ComponentCount(const std::string& type) {
  if (type == "SCALAR") return 1;
  if (type == "VEC2") return 2;
  if (type == "VEC3") return 3;
  if (type == "VEC4") return 4;
  return 0;  // matrices: no attribute read here is one
}

// An accessor's elements; every element lies inside the BIN chunk (checked
// when it is made).
struct Accessor {
  std::string name;  // e.g. "meshes[0].primitives[1] POSITION (accessors[3])", for messages
  const unsigned char* first = nullptr;
  size_t stride = 0, count = 0;
  uint64_t component_type = 0;
  std::string type;
  bool normalized = false;

  // Component c of element i as stored (integers not normalised).
  double Get(size_t i, int c) const {
    const unsigned char* p = first + i * stride + static_cast<size_t>(c) * ComponentSize(component_type);
    switch (component_type) {
      case kByte: return static_cast<int8_t>(p[0]);
      case kUnsignedByte: return p[0];
      case kShort: return static_cast<int16_t>(p[0] | p[1] << 8);
      case kUnsignedShort: return p[0] | p[1] << 8;
      case kUnsignedInt: return U32(p);
      case kFloat: return std::bit_cast<float>(U32(p));
      default: return 0;
    }
  }
  std::string Kind() const { return ComponentName(component_type) + " " + type; }
};

class GlbReader {
 public:
  GlbReader(const std::string& path, const json& doc, std::optional<std::string_view> bin)
      : path_(path), doc_(doc), bin_(bin) {}

  Expected<Mesh> Read();

 private:
  Status Fail(const std::string& what) const { return Status::Error(path_ + ": " + what); }
  Status Fail(const Status& inner) const { return Fail(inner.message()); }

  Status CheckRequiredExtensions() const;
  Expected<std::vector<uint64_t>> RootNodes() const;
  Status Walk(const std::vector<uint64_t>& roots);
  Expected<Eigen::Matrix4d> LocalTransform(const json& node, const std::string& where) const;
  Status AddMesh(uint64_t index, const Eigen::Matrix4d& world, const std::string& where);
  Status AddPrimitive(const json& primitive, const std::string& where, const Eigen::Matrix4d& world);
  Expected<std::vector<uint32_t>> Corners(const json& primitive, const std::string& where, size_t vertex_count) const;
  Status AddGrey(const json& attributes, const std::string& where, size_t vertex_count);
  struct View {
    std::string name;  // "bufferViews[i]"
    uint64_t offset = 0, length = 0;
    std::optional<uint64_t> stride;
  };
  Expected<View> GetView(uint64_t index, const std::string& where) const;
  Expected<Accessor> GetAccessor(uint64_t index, const std::string& what) const;
  Expected<uint64_t> BufferLength(uint64_t index, const std::string& where) const;

  const std::string& path_;
  const json& doc_;
  std::optional<std::string_view> bin_;
  Mesh mesh_;
  bool all_coloured_ = true;
  std::set<uint64_t> other_modes_;  // modes of primitives skipped (not triangles)
};

Status GlbReader::CheckRequiredExtensions() const {
  const json* required = Find(doc_, "extensionsRequired");
  if (required == nullptr || !required->is_array() || required->empty()) return Status::Ok();
  std::string names;
  for (const json& name : *required)
    names += (names.empty() ? "" : ", ") + (name.is_string() ? name.get<std::string>() : name.dump());
  return Fail("the file requires the glTF extension " + names +
              ", which is not read (export the mesh without it, e.g. uncompressed)");
}

// The default scene's nodes: `scene`, else scene 0, else (no scenes) every
// node that is no node's child.
Expected<std::vector<uint64_t>> GlbReader::RootNodes() const {
  std::vector<uint64_t> roots;
  const json* scenes = Find(doc_, "scenes");
  if (Find(doc_, "scene") != nullptr || (scenes != nullptr && scenes->is_array() && !scenes->empty())) {
    Expected<uint64_t> index = Unsigned(doc_, "scene", "the file", 0);
    if (!index) return Fail(index.status());
    Expected<const json*> scene = Item(doc_, "scenes", *index, "scene");
    if (!scene) return Fail(scene.status());
    const json* nodes = Find(**scene, "nodes");
    if (nodes == nullptr) return roots;
    if (!nodes->is_array()) return Fail("scenes[" + Str(*index) + "].nodes is not an array");
    for (const json& n : *nodes) {
      if (!n.is_number_unsigned()) return Fail("scenes[" + Str(*index) + "].nodes holds a non-index");
      roots.push_back(n.get<uint64_t>());
    }
    return roots;
  }
  const json* nodes = Find(doc_, "nodes");
  if (nodes == nullptr || !nodes->is_array()) return roots;
  std::vector<bool> is_child(nodes->size(), false);
  for (const json& node : *nodes)
    if (const json* children = Find(node, "children"); children != nullptr && children->is_array())
      for (const json& c : *children)
        if (c.is_number_unsigned() && c.get<uint64_t>() < is_child.size()) is_child[c.get<uint64_t>()] = true;
  for (size_t i = 0; i < is_child.size(); ++i)
    if (!is_child[i]) roots.push_back(i);
  return roots;
}

// Depth first without recursion (a deep hierarchy cannot exhaust the
// stack); a node reached twice is a cycle or a node with two parents.
Status GlbReader::Walk(const std::vector<uint64_t>& roots) {
  const json* nodes = Find(doc_, "nodes");
  std::vector<bool> seen(nodes != nullptr && nodes->is_array() ? nodes->size() : 0, false);
  std::vector<std::pair<uint64_t, Eigen::Matrix4d>> stack;
  for (auto r = roots.rbegin(); r != roots.rend(); ++r) stack.emplace_back(*r, Eigen::Matrix4d::Identity());
  while (!stack.empty()) {
    const auto [index, parent] = stack.back();
    stack.pop_back();
    const std::string where = "nodes[" + Str(index) + "]";
    Expected<const json*> node = Item(doc_, "nodes", index, "a scene or node");
    if (!node) return Fail(node.status());
    if (seen[index]) return Fail(where + " is reached twice: the node hierarchy is not a tree (a cycle?)");
    seen[index] = true;
    Expected<Eigen::Matrix4d> local = LocalTransform(**node, where);
    if (!local) return local.status();
    const Eigen::Matrix4d world = parent * *local;
    if (Find(**node, "mesh") != nullptr) {
      Expected<uint64_t> mesh = Unsigned(**node, "mesh", where);
      if (!mesh) return Fail(mesh.status());
      if (Status s = AddMesh(*mesh, world, where); !s) return s;
    }
    const json* children = Find(**node, "children");
    if (children == nullptr) continue;
    if (!children->is_array()) return Fail(where + ".children is not an array");
    for (auto c = children->rbegin(); c != children->rend(); ++c) {
      if (!c->is_number_unsigned()) return Fail(where + ".children holds a non-index");
      stack.emplace_back(c->get<uint64_t>(), world);
    }
  }
  return Status::Ok();
}

// A node's matrix (column-major), or translation * rotation * scale.
Expected<Eigen::Matrix4d> GlbReader::LocalTransform(const json& node, const std::string& where) const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  if (Find(node, "matrix") != nullptr) {
    Expected<std::vector<double>> v = Numbers(node, "matrix", 16, where);
    if (!v) return Fail(v.status());
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) m(r, c) = (*v)[4 * c + r];
    return m;
  }
  if (Find(node, "translation") != nullptr) {
    Expected<std::vector<double>> t = Numbers(node, "translation", 3, where);
    if (!t) return Fail(t.status());
    m.topRightCorner<3, 1>() = Eigen::Vector3d((*t)[0], (*t)[1], (*t)[2]);
  }
  if (Find(node, "rotation") != nullptr) {
    Expected<std::vector<double>> q = Numbers(node, "rotation", 4, where);
    if (!q) return Fail(q.status());
    Eigen::Quaterniond rotation((*q)[3], (*q)[0], (*q)[1], (*q)[2]);  // glTF stores x, y, z, w
    if (!(rotation.norm() > 0)) return Fail(where + ".rotation is not a rotation (zero quaternion)");
    m.topLeftCorner<3, 3>() = rotation.normalized().toRotationMatrix();
  }
  if (Find(node, "scale") != nullptr) {
    Expected<std::vector<double>> s = Numbers(node, "scale", 3, where);
    if (!s) return Fail(s.status());
    m.topLeftCorner<3, 3>() *= Eigen::Vector3d((*s)[0], (*s)[1], (*s)[2]).asDiagonal();
  }
  return m;
}

std::string ModeName(uint64_t mode) {
  static const char* const kNames[] = {"points",    "lines",          "line loop",   "line strip",
                                       "triangles", "triangle strip", "triangle fan"};
  return Str(mode) + (mode < 7 ? std::string(" (") + kNames[mode] + ")" : "");
}

Status GlbReader::AddMesh(uint64_t index, const Eigen::Matrix4d& world, const std::string& where) {
  Expected<const json*> mesh = Item(doc_, "meshes", index, where);
  if (!mesh) return Fail(mesh.status());
  const std::string name = "meshes[" + Str(index) + "]";
  const json* primitives = Find(**mesh, "primitives");
  if (primitives == nullptr || !primitives->is_array()) return Fail(name + " has no primitives array");
  for (size_t p = 0; p < primitives->size(); ++p) {
    const json& primitive = (*primitives)[p];
    const std::string at = name + ".primitives[" + Str(p) + "]";
    if (!primitive.is_object()) return Fail(at + " is not a JSON object");
    Expected<uint64_t> mode = Unsigned(primitive, "mode", at, kTriangles);
    if (!mode) return Fail(mode.status());
    if (*mode != kTriangles) {
      other_modes_.insert(*mode);
      continue;
    }
    if (Status s = AddPrimitive(primitive, at, world); !s) return s;
  }
  return Status::Ok();
}

// The usable length of a buffer: only buffers[0] without a uri, the BIN chunk.
Expected<uint64_t> GlbReader::BufferLength(uint64_t index, const std::string& where) const {
  Expected<const json*> buffer = Item(doc_, "buffers", index, where);
  if (!buffer) return Fail(buffer.status());
  const std::string name = "buffers[" + Str(index) + "]";
  if (Find(**buffer, "uri") != nullptr)
    return Fail(name + " has a uri: external buffers are not read; pack the file as a self-contained .glb");
  if (index != 0) return Fail(name + " has no uri, but only buffers[0] can be the BIN chunk");
  if (!bin_) return Fail(name + " is the BIN chunk, but the file has none (truncated?)");
  Expected<uint64_t> length = Unsigned(**buffer, "byteLength", name);
  if (!length) return Fail(length.status());
  if (*length > bin_->size())
    return Fail("truncated: " + name + " is " + Str(*length) + " bytes, the BIN chunk " + Str(bin_->size()));
  return *length;
}

// A bufferView's bytes, inside buffers[0] (the BIN chunk).
Expected<GlbReader::View> GlbReader::GetView(uint64_t index, const std::string& where) const {
  View v;
  v.name = "bufferViews[" + Str(index) + "]";
  Expected<const json*> view = Item(doc_, "bufferViews", index, where);
  if (!view) return Fail(view.status());
  Expected<uint64_t> buffer = Unsigned(**view, "buffer", v.name), offset = Unsigned(**view, "byteOffset", v.name, 0),
                     length = Unsigned(**view, "byteLength", v.name);
  for (const Expected<uint64_t>* e : {&buffer, &offset, &length})
    if (!*e) return Fail(e->status());
  if (Find(**view, "byteStride") != nullptr) {
    Expected<uint64_t> stride = Unsigned(**view, "byteStride", v.name);
    if (!stride) return Fail(stride.status());
    v.stride = *stride;
  }
  Expected<uint64_t> buffer_length = BufferLength(*buffer, v.name);
  if (!buffer_length) return buffer_length.status();
  if (*offset > *buffer_length || *length > *buffer_length - *offset)
    return Fail(v.name + " (" + Str(*length) + " bytes from byte " + Str(*offset) + ") lies outside buffers[0] (" +
                Str(*buffer_length) + " bytes)");
  v.offset = *offset;
  v.length = *length;
  return v;
}

Expected<Accessor> GlbReader::GetAccessor(uint64_t index, const std::string& what) const {
  Accessor a;
  a.name = what + " (accessors[" + Str(index) + "])";
  Expected<const json*> accessor = Item(doc_, "accessors", index, what);
  if (!accessor) return Fail(accessor.status());
  const json& j = **accessor;
  if (Find(j, "sparse") != nullptr) return Fail(a.name + " is sparse; sparse accessors are not read");
  if (Find(j, "bufferView") == nullptr) return Fail(a.name + " has no bufferView (zero-filled accessors are not read)");
  Expected<uint64_t> view_index = Unsigned(j, "bufferView", a.name), count = Unsigned(j, "count", a.name),
                     offset = Unsigned(j, "byteOffset", a.name, 0), component = Unsigned(j, "componentType", a.name);
  for (const Expected<uint64_t>* e : {&view_index, &count, &offset, &component})
    if (!*e) return Fail(e->status());
  const json* type = Find(j, "type");
  a.type = type != nullptr && type->is_string() ? type->get<std::string>() : "";
  const json* normalized = Find(j, "normalized");
  a.normalized = normalized != nullptr && normalized->is_boolean() && normalized->get<bool>();
  a.component_type = *component;
  const uint64_t element = static_cast<uint64_t>(ComponentSize(*component)) * ComponentCount(a.type);
  if (element == 0) return Fail(a.name + " is " + a.Kind() + ", not a glTF vector or scalar accessor");
  if (*count == 0) return Fail(a.name + " has count 0");

  Expected<View> view = GetView(*view_index, a.name);
  if (!view) return view.status();
  const uint64_t stride = view->stride.value_or(element);
  // A stride of at least the element's size bounds the count by the file.
  if (stride < element)
    return Fail(view->name + " has byteStride " + Str(stride) + ", less than " + a.name + "'s " + Str(element) +
                "-byte elements");
  // The last element must end inside the bufferView (no product can overflow).
  if (*offset > view->length || element > view->length - *offset ||
      *count - 1 > (view->length - *offset - element) / stride)
    return Fail(a.name + ": " + Str(*count) + " elements of " + Str(element) + " bytes every " + Str(stride) +
                " from byte " + Str(*offset) + " do not fit in " + view->name + " (" + Str(view->length) + " bytes)");
  a.first = Bytes(*bin_) + view->offset + *offset;
  a.stride = static_cast<size_t>(stride);
  a.count = static_cast<size_t>(*count);
  return a;
}

// The primitive's triangle corners: its indices, or 0 .. n-1 without them.
Expected<std::vector<uint32_t>> GlbReader::Corners(const json& primitive, const std::string& where,
                                                   size_t vertex_count) const {
  std::vector<uint32_t> corners;
  if (Find(primitive, "indices") == nullptr) {
    corners.resize(vertex_count);
    for (size_t i = 0; i < vertex_count; ++i) corners[i] = static_cast<uint32_t>(i);
  } else {
    Expected<uint64_t> index = Unsigned(primitive, "indices", where);
    if (!index) return Fail(index.status());
    Expected<Accessor> indices = GetAccessor(*index, where + " indices");
    if (!indices) return indices.status();
    const uint64_t t = indices->component_type;
    if (indices->type != "SCALAR" || !(t == kUnsignedByte || t == kUnsignedShort || t == kUnsignedInt))
      return Fail(indices->name + " is " + indices->Kind() +
                  ", expected UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT SCALAR");
    corners.resize(indices->count);
    for (size_t i = 0; i < indices->count; ++i) {
      const double v = indices->Get(i, 0);
      if (v >= static_cast<double>(vertex_count))
        return Fail(indices->name + ": index " + Str(i) + " is " + Str(static_cast<uint64_t>(v)) + ", out of range (" +
                    Str(vertex_count) + " vertices)");
      corners[i] = static_cast<uint32_t>(v);
    }
  }
  if (corners.size() % 3 != 0)
    return Fail(where + " has " + Str(corners.size()) + " corners, not a multiple of 3 (triangles)");
  return corners;
}

// Appends the primitive's COLOR_0 as grey, or notes that it has none.
Status GlbReader::AddGrey(const json& attributes, const std::string& where, size_t vertex_count) {
  if (Find(attributes, "COLOR_0") == nullptr) {
    all_coloured_ = false;
    return Status::Ok();
  }
  Expected<uint64_t> index = Unsigned(attributes, "COLOR_0", where + ".attributes");
  if (!index) return Fail(index.status());
  Expected<Accessor> colour = GetAccessor(*index, where + " COLOR_0");
  if (!colour) return colour.status();
  const uint64_t t = colour->component_type;
  const bool integer = t == kUnsignedByte || t == kUnsignedShort;
  if ((colour->type != "VEC3" && colour->type != "VEC4") || !(t == kFloat || (integer && colour->normalized)))
    return Fail(colour->name + " is " + colour->Kind() + (integer ? " (not normalized)" : "") +
                ", expected FLOAT, or normalized UNSIGNED_BYTE or UNSIGNED_SHORT, VEC3 or VEC4");
  if (colour->count != vertex_count)
    return Fail(colour->name + " has " + Str(colour->count) + " colours for " + Str(vertex_count) + " vertices");
  const double scale = t == kUnsignedByte ? 1.0 / 255 : t == kUnsignedShort ? 1.0 / 65535 : 1.0;
  for (size_t i = 0; i < vertex_count; ++i) {
    const double mean = scale * (colour->Get(i, 0) + colour->Get(i, 1) + colour->Get(i, 2)) / 3;
    const double grey = 255 * mean;
    mesh_.grey.push_back(static_cast<uint8_t>(std::lround(grey >= 0 ? std::min(grey, 255.0) : 0.0)));
  }
  return Status::Ok();
}

Status GlbReader::AddPrimitive(const json& primitive, const std::string& where, const Eigen::Matrix4d& world) {
  const json* attributes = Find(primitive, "attributes");
  if (attributes == nullptr || !attributes->is_object()) return Fail(where + " has no attributes");
  Expected<uint64_t> index = Unsigned(*attributes, "POSITION", where + ".attributes");
  if (!index) return Fail(index.status());
  Expected<Accessor> positions = GetAccessor(*index, where + " POSITION");
  if (!positions) return positions.status();
  if (positions->component_type != kFloat || positions->type != "VEC3")
    return Fail(positions->name + " is " + positions->Kind() + ", expected FLOAT VEC3");
  const size_t n = positions->count, base = mesh_.vertices_mm.size();
  if (n > static_cast<size_t>(std::numeric_limits<int>::max()) - base)
    return Fail(where + ": more vertices in all than 32-bit indices address");
  Expected<std::vector<uint32_t>> corners = Corners(primitive, where, n);
  if (!corners) return corners.status();
  if (Status s = AddGrey(*attributes, where, n); !s) return s;

  const Eigen::Matrix3d linear = world.topLeftCorner<3, 3>();
  const Eigen::Vector3d shift = world.topRightCorner<3, 1>();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p =
        linear * Eigen::Vector3d(positions->Get(i, 0), positions->Get(i, 1), positions->Get(i, 2)) + shift;
    if (!(p.cwiseAbs().maxCoeff() <= std::numeric_limits<float>::max()))  // false for NaN too
      return Fail(positions->name + ": vertex " + Str(i) + " is not finite (after its node's transform)");
    mesh_.vertices_mm.push_back(p.cast<float>());
  }
  // A mirroring transform turns counter-clockwise triangles clockwise: glTF
  // then means the other winding, which swapping two corners restores.
  const bool mirrored = linear.determinant() < 0;
  const int b = static_cast<int>(base);
  for (size_t k = 0; k < corners->size(); k += 3) {
    const int c0 = b + static_cast<int>((*corners)[k]), c1 = b + static_cast<int>((*corners)[k + 1]),
              c2 = b + static_cast<int>((*corners)[k + 2]);
    mesh_.faces.emplace_back(c0, mirrored ? c2 : c1, mirrored ? c1 : c2);
  }
  return Status::Ok();
}

Expected<Mesh> GlbReader::Read() {
  if (Status s = CheckRequiredExtensions(); !s) return s;
  const json* meshes = Find(doc_, "meshes");
  if (meshes == nullptr || !meshes->is_array() || meshes->empty()) return Fail("no triangles: the file has no meshes");
  Expected<std::vector<uint64_t>> roots = RootNodes();
  if (!roots) return roots.status();
  if (Status s = Walk(*roots); !s) return s;
  if (mesh_.faces.empty()) {
    if (other_modes_.empty()) return Fail("no triangles: the default scene reaches no mesh");
    std::string modes;
    for (uint64_t m : other_modes_) modes += (modes.empty() ? "" : ", ") + ModeName(m);
    return Fail("no triangles: the scene's primitives are of mode " + modes + "; only mode 4 (triangles) is read");
  }
  if (!all_coloured_) mesh_.grey.clear();
  return std::move(mesh_);
}

}  // namespace

Expected<Mesh> ReadGlb(const std::string& path) {
  Expected<std::string> bytes = ReadFileBytes(path, "mesh");
  if (!bytes) return bytes.status();
  Expected<Glb> glb = SplitGlb(*bytes, path);
  if (!glb) return glb.status();
  // The chunk is padded with spaces; some writers pad with NULs, which JSON
  // does not allow after the value.
  std::string_view text = glb->json;
  while (!text.empty() && (text.back() == '\0' || text.back() == ' ')) text.remove_suffix(1);
  json doc;
  try {
    doc = json::parse(text.begin(), text.end());
  } catch (const json::exception& e) {
    return Status::Error(path + ": the JSON chunk does not parse: " + e.what());
  }
  if (!doc.is_object()) return Status::Error(path + ": the JSON chunk is not a JSON object");
  // The reader checks every member it reads; a json exception here would be
  // a missed check, reported rather than thrown across the API.
  try {
    return GlbReader(path, doc, glb->bin).Read();
  } catch (const json::exception& e) {
    return Status::Error(path + ": malformed glTF JSON: " + e.what());
  }
}

}  // namespace articula::io
