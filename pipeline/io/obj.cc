#include "pipeline/io/obj.h"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <vector>

namespace articula::io {

Expected<Mesh> ReadObj(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status::Error(path + ": cannot open mesh");
  Mesh mesh;
  std::string line;
  size_t line_no = 0;
  const auto fail = [&](const std::string& what) {
    return Status::Error(path + ":" + std::to_string(line_no) + ": " + what);
  };
  std::vector<int> polygon;
  while (std::getline(in, line)) {
    ++line_no;
    std::istringstream ls(line);
    std::string key;
    if (!(ls >> key) || key[0] == '#') continue;
    if (key == "v") {
      double x = 0, y = 0, z = 0;
      if (!(ls >> x >> y >> z) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
        return fail("a vertex needs three finite coordinates");
      mesh.vertices_mm.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
    } else if (key == "f") {
      polygon.clear();
      std::string corner;
      while (ls >> corner) {
        char* end = nullptr;
        const long i = std::strtol(corner.c_str(), &end, 10);
        if (end == corner.c_str() || (*end != '\0' && *end != '/') || i == 0)
          return fail("face corner '" + corner + "': expected a vertex index");
        const long n = static_cast<long>(mesh.vertices_mm.size());
        const long index = i > 0 ? i - 1 : n + i;
        if (index < 0 || index >= n)
          return fail("face corner " + corner + " names a vertex that is not there (" + std::to_string(n) + " so far)");
        polygon.push_back(static_cast<int>(index));
      }
      if (polygon.size() < 3) return fail("a face needs at least three corners");
      for (size_t k = 1; k + 1 < polygon.size(); ++k) mesh.faces.emplace_back(polygon[0], polygon[k], polygon[k + 1]);
    }
  }
  if (mesh.vertices_mm.empty()) return Status::Error(path + ": no vertices (not an OBJ mesh)");
  if (mesh.faces.empty()) return Status::Error(path + ": " + std::to_string(mesh.vertices_mm.size()) + " vertices but no faces");
  return mesh;
}

}  // namespace articula::io
