#include "pipeline/io/gltf_morph.h"

#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>

#include "pipeline/core/json_string.h"
#include "pipeline/io/atomic_file.h"

namespace articula::io {

namespace {

// GLB stores little-endian integers and floats; the buffers are copied as
// they lie in memory.
static_assert(std::endian::native == std::endian::little, "the GLB writer assumes a little-endian host");

constexpr uint32_t kGlbMagic = 0x46546C67;       // "glTF"
constexpr uint32_t kGlbVersion = 2;
constexpr uint32_t kChunkJson = 0x4E4F534A;      // "JSON"
constexpr uint32_t kChunkBin = 0x004E4942;       // "BIN\0"
constexpr int kUnsignedByte = 5121, kUnsignedInt = 5125, kFloat = 5126;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;
constexpr int kTriangles = 4;

cv::Vec3f GltfFromCam(const cv::Vec3f& p_mm) {
  return {static_cast<float>(1e-3 * p_mm[0]), static_cast<float>(-1e-3 * p_mm[1]),
          static_cast<float>(-1e-3 * p_mm[2])};
}

bool Finite(const cv::Vec3f& p) { return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]); }

// Built with append: GCC 12 gives a false -Wrestrict on "(" + std::string.
std::string Vec(const cv::Vec3f& p) {
  std::string out(1, '(');
  out.append(std::to_string(p[0])).append(", ").append(std::to_string(p[1])).append(", ");
  return out.append(std::to_string(p[2])).append(")");
}

// The shortest decimal that reads back as the float's exact value (as a
// double): accessor min/max must equal the data, and the validator compares.
std::string Num(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string Target(size_t t, const MorphTarget& target) {
  return "morph target " + std::to_string(t) + " (" + JsonString(target.name) + ")";
}

// The shortest decimal that reads back as the same float: 0.04, not
// 0.03999999910593033, in messages.
std::string Short(float v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

Status CheckAnimation(const MorphMesh& mesh, const std::string& path) {
  const MorphAnimation& a = *mesh.animation;
  const std::string what = "the animation " + JsonString(a.name);
  const auto error = [&](const std::string& why) { return Status::Error(path + ": " + what + why); };
  const size_t nk = a.times_s.size(), nt = mesh.targets.size();
  if (nt == 0) return error(" animates morph weights, but the mesh has no morph targets");
  if (nk == 0) return error(" has no keys");
  for (size_t k = 0; k < nk; ++k) {
    const float t = a.times_s[k];
    const std::string key = ": the time of key " + std::to_string(k) + " (" + Short(t) + " s)";
    if (!std::isfinite(t)) return error(key + " is not finite");
    if (t < 0) return error(key + " is negative (times start at 0 or later)");
    if (k > 0 && !(t > a.times_s[k - 1]))
      return error(key + " is not after key " + std::to_string(k - 1) + "'s (" + Short(a.times_s[k - 1]) +
                   " s): times must strictly increase");
  }
  if (a.weights.size() != nk * nt)
    return error(" has " + std::to_string(a.weights.size()) + " weights for " + std::to_string(nk) + " keys x " +
                 std::to_string(nt) + " targets (" + std::to_string(nk * nt) + ", key-major)");
  for (size_t i = 0; i < a.weights.size(); ++i)
    if (!std::isfinite(a.weights[i]))
      return error(": the weight of " + Target(i % nt, mesh.targets[i % nt]) + " at key " + std::to_string(i / nt) +
                   " is not finite (" + Short(a.weights[i]) + ")");
  return Status::Ok();
}

Status Check(const MorphMesh& mesh, const std::string& path) {
  const auto error = [&](const std::string& what) { return Status::Error(path + ": " + what); };
  const size_t nv = mesh.vertices.size();
  if (nv == 0) return error("the mesh has no vertices");
  if (mesh.faces.empty()) return error("the mesh has no triangles");
  if (mesh.faces.size() % 3 != 0)
    return error("the mesh has " + std::to_string(mesh.faces.size()) +
                 " face indices, not a multiple of 3 (3 per triangle)");
  // 0xFFFFFFFF is glTF's primitive restart value, never a valid index.
  if (nv >= std::numeric_limits<uint32_t>::max())
    return error(std::to_string(nv) + " vertices are more than 32-bit indices can address");
  for (size_t i = 0; i < mesh.faces.size(); ++i)
    if (mesh.faces[i] >= nv)
      return error("face index " + std::to_string(i) + " (triangle " + std::to_string(i / 3) + ") is " +
                   std::to_string(mesh.faces[i]) + ", but the mesh has " + std::to_string(nv) + " vertices");
  if (!mesh.grey.empty() && mesh.grey.size() != nv)
    return error("grey has " + std::to_string(mesh.grey.size()) + " values for " + std::to_string(nv) +
                 " vertices (one per vertex, or none)");
  for (size_t i = 0; i < nv; ++i)
    if (!Finite(mesh.vertices[i])) return error("vertex " + std::to_string(i) + " is not finite " + Vec(mesh.vertices[i]));
  for (size_t t = 0; t < mesh.targets.size(); ++t) {
    const MorphTarget& target = mesh.targets[t];
    if (target.displacements.size() != nv)
      return error(Target(t, target) + " has " + std::to_string(target.displacements.size()) +
                   " displacements for " + std::to_string(nv) + " vertices (one per vertex)");
    for (size_t i = 0; i < nv; ++i)
      if (!Finite(target.displacements[i]))
        return error(Target(t, target) + ": the displacement of vertex " + std::to_string(i) + " is not finite " +
                     Vec(target.displacements[i]));
  }
  if (mesh.animation) return CheckAnimation(mesh, path);
  return Status::Ok();
}

// Per vertex, the sum of its faces' cross products (twice their areas times
// their unit normals), normalised. A vertex no triangle with an area
// touches gets +z, toward the viewer: NORMAL must be unit length.
std::vector<cv::Vec3f> AreaWeightedNormals(const std::vector<cv::Vec3f>& v, const std::vector<uint32_t>& faces) {
  std::vector<cv::Vec3d> sum(v.size(), cv::Vec3d(0, 0, 0));
  for (size_t f = 0; f + 2 < faces.size(); f += 3) {
    const cv::Vec3d a = v[faces[f]], b = v[faces[f + 1]], c = v[faces[f + 2]];
    const cv::Vec3d n = (b - a).cross(c - a);
    for (int k = 0; k < 3; ++k) sum[faces[f + k]] += n;
  }
  std::vector<cv::Vec3f> normals(v.size());
  for (size_t i = 0; i < v.size(); ++i) {
    const double length = cv::norm(sum[i]);
    normals[i] = length > 0 ? cv::Vec3f(sum[i] / length) : cv::Vec3f(0, 0, 1);
  }
  return normals;
}

// The binary buffer, one bufferView per accessor, each starting on 4 bytes.
// Animation data has no target (kNoTarget): it is not for the GPU, and the
// validator reports a target there as a usage conflict.
constexpr int kNoTarget = 0;

struct BinBuilder {
  std::string bin;
  std::string views;  // the bufferViews' JSON objects, comma-separated
  int count = 0;

  int Add(const void* data, size_t bytes, int target) {
    if (count > 0) views += ",";
    views += "{\"buffer\":0,\"byteOffset\":" + std::to_string(bin.size()) + ",\"byteLength\":" + std::to_string(bytes);
    if (target != kNoTarget) views += ",\"target\":" + std::to_string(target);
    views += "}";
    bin.append(static_cast<const char*>(data), bytes);
    bin.append((4 - bin.size() % 4) % 4, '\0');
    return count++;
  }
};

std::string MinMax(const std::vector<cv::Vec3f>& p) {
  cv::Vec3f lo = p[0], hi = p[0];
  for (const cv::Vec3f& q : p)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], q[k]);
      hi[k] = std::max(hi[k], q[k]);
    }
  return ",\"min\":[" + Num(lo[0]) + "," + Num(lo[1]) + "," + Num(lo[2]) + "],\"max\":[" + Num(hi[0]) + "," +
         Num(hi[1]) + "," + Num(hi[2]) + "]";
}

std::string Accessor(int view, int component_type, size_t count, const char* type, const std::string& more = "") {
  return "{\"bufferView\":" + std::to_string(view) + ",\"componentType\":" + std::to_string(component_type) +
         ",\"count\":" + std::to_string(count) + ",\"type\":\"" + type + "\"" + more + "}";
}

void AppendU32(std::string* out, uint32_t v) { out->append(reinterpret_cast<const char*>(&v), 4); }

Expected<std::string> EncodeGlb(const MorphMesh& mesh, const std::string& path) {
  const size_t nv = mesh.vertices.size();
  BinBuilder bin;
  std::vector<std::string> accessors;

  const int indices = static_cast<int>(accessors.size());
  accessors.push_back(Accessor(bin.Add(mesh.faces.data(), mesh.faces.size() * 4, kElementArrayBuffer), kUnsignedInt,
                               mesh.faces.size(), "SCALAR"));

  std::vector<cv::Vec3f> positions(nv);
  for (size_t i = 0; i < nv; ++i) positions[i] = GltfFromCam(mesh.vertices[i]);
  const int position = static_cast<int>(accessors.size());
  accessors.push_back(
      Accessor(bin.Add(positions.data(), nv * 12, kArrayBuffer), kFloat, nv, "VEC3", MinMax(positions)));

  const std::vector<cv::Vec3f> normals = AreaWeightedNormals(positions, mesh.faces);
  const int normal = static_cast<int>(accessors.size());
  accessors.push_back(Accessor(bin.Add(normals.data(), nv * 12, kArrayBuffer), kFloat, nv, "VEC3"));

  int color = -1;
  if (!mesh.grey.empty()) {
    // VEC4, not VEC3: vertex attribute elements must start on 4 bytes.
    std::vector<uint8_t> rgba(nv * 4);
    for (size_t i = 0; i < nv; ++i) {
      rgba[4 * i] = rgba[4 * i + 1] = rgba[4 * i + 2] = mesh.grey[i];
      rgba[4 * i + 3] = 255;
    }
    color = static_cast<int>(accessors.size());
    accessors.push_back(Accessor(bin.Add(rgba.data(), rgba.size(), kArrayBuffer), kUnsignedByte, nv, "VEC4",
                                 ",\"normalized\":true"));
  }

  std::vector<int> targets;
  std::vector<cv::Vec3f> displacements(nv);
  for (const MorphTarget& target : mesh.targets) {
    for (size_t i = 0; i < nv; ++i) displacements[i] = GltfFromCam(target.displacements[i]);
    targets.push_back(static_cast<int>(accessors.size()));
    accessors.push_back(Accessor(bin.Add(displacements.data(), nv * 12, kArrayBuffer), kFloat, nv, "VEC3",
                                 MinMax(displacements)));
  }

  const std::string name = mesh.name.empty() ? "" : "\"name\":" + JsonString(mesh.name) + ",";
  std::string json = "{\"asset\":{\"version\":\"2.0\",\"generator\":\"Articula\"},\"scene\":0,"
                     "\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{" + name + "\"mesh\":0}],\"meshes\":[{" + name +
                     "\"primitives\":[{\"attributes\":{\"POSITION\":" + std::to_string(position) +
                     ",\"NORMAL\":" + std::to_string(normal);
  if (color >= 0) json += ",\"COLOR_0\":" + std::to_string(color);
  json += "},\"indices\":" + std::to_string(indices) + ",\"material\":0,\"mode\":" + std::to_string(kTriangles);
  if (!targets.empty()) {
    // glTF forbids empty arrays: without targets there are no targets,
    // weights or names at all.
    std::string list, weights, names;
    for (size_t t = 0; t < targets.size(); ++t) {
      const char* sep = t == 0 ? "" : ",";
      list.append(sep).append("{\"POSITION\":").append(std::to_string(targets[t])).append("}");
      weights.append(sep).append("0");
      names.append(sep).append(JsonString(mesh.targets[t].name));
    }
    json += ",\"targets\":[" + list + "]}],\"weights\":[" + weights + "],\"extras\":{\"targetNames\":[" + names + "]}}]";
  } else {
    json += "}]}]";
  }
  if (mesh.animation) {
    // The one channel drives node 0's weights: the sampler's output holds
    // #targets values per key, key after key, as glTF lays out morph weights.
    const MorphAnimation& a = *mesh.animation;
    const size_t nk = a.times_s.size();
    const int input = static_cast<int>(accessors.size());
    accessors.push_back(Accessor(bin.Add(a.times_s.data(), nk * 4, kNoTarget), kFloat, nk, "SCALAR",
                                 ",\"min\":[" + Num(a.times_s.front()) + "],\"max\":[" + Num(a.times_s.back()) + "]"));
    const int output = static_cast<int>(accessors.size());
    accessors.push_back(
        Accessor(bin.Add(a.weights.data(), a.weights.size() * 4, kNoTarget), kFloat, a.weights.size(), "SCALAR"));
    json += ",\"animations\":[{";
    if (!a.name.empty()) json += "\"name\":" + JsonString(a.name) + ",";
    json += "\"samplers\":[{\"input\":" + std::to_string(input) + ",\"output\":" + std::to_string(output) +
            ",\"interpolation\":\"LINEAR\"}],\"channels\":[{\"sampler\":0,\"target\":{\"node\":0,\"path\":\"weights\"}}]}]";
  }
  // glTF's default material is fully metallic, which renders black without
  // an environment (three.js): a white dielectric (roughness 1, the
  // default: matte) shows the shape, tinted by COLOR_0.
  json += ",\"materials\":[{\"name\":\"surface\",\"pbrMetallicRoughness\":{\"metallicFactor\":0}}]";
  json += ",\"accessors\":[";
  for (size_t a = 0; a < accessors.size(); ++a) json += (a == 0 ? "" : ",") + accessors[a];
  json += "],\"bufferViews\":[" + bin.views + "],\"buffers\":[{\"byteLength\":" + std::to_string(bin.bin.size()) + "}]}";
  json.append((4 - json.size() % 4) % 4, ' ');

  const uint64_t total = 12 + 8 + json.size() + 8 + bin.bin.size();
  if (total > std::numeric_limits<uint32_t>::max())
    return Status::Error(path + ": " + std::to_string(total) + " bytes are more than a GLB file can hold (4 GiB)");
  std::string glb;
  glb.reserve(total);
  AppendU32(&glb, kGlbMagic);
  AppendU32(&glb, kGlbVersion);
  AppendU32(&glb, static_cast<uint32_t>(total));
  AppendU32(&glb, static_cast<uint32_t>(json.size()));
  AppendU32(&glb, kChunkJson);
  glb += json;
  AppendU32(&glb, static_cast<uint32_t>(bin.bin.size()));
  AppendU32(&glb, kChunkBin);
  glb += bin.bin;
  return glb;
}

}  // namespace

Status WriteMorphGlb(const MorphMesh& mesh, const std::string& path) {
  if (Status s = Check(mesh, path); !s) return s;
  Expected<std::string> glb = EncodeGlb(mesh, path);
  if (!glb) return glb.status();
  return WriteFileAtomically(path, *glb);
}

}  // namespace articula::io
