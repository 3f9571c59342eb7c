#include "pipeline/io/output_files.h"

#include <filesystem>
#include <fstream>
#include <memory>

#include <opencv2/imgcodecs.hpp>

#include "pipeline/io/atomic_file.h"
#include "pipeline/io/pcd.h"
#include "pipeline/io/ply.h"
#include "pipeline/io/surface_picture.h"

namespace articula::io {

namespace {

std::string Extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

Status WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return Status::Error("cannot create file");
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.flush();
  return out ? Status::Ok() : Status::Error("write failed (disk full?)");
}

}  // namespace

Status CheckOutputPaths(const std::vector<std::string>& paths) {
  if (paths.empty()) return Status::Error("no output file given (expected -o OUT.pcd|.ply|.png)");
  for (const std::string& p : paths) {
    const std::string ext = Extension(p);
    if (ext != ".pcd" && ext != ".ply" && ext != ".png")
      return Status::Error(p + ": unknown output type '" + ext + "' (expected .pcd, .ply or .png)");
    std::filesystem::path dir = std::filesystem::path(p).parent_path();
    std::error_code ec;
    if (!dir.empty() && !std::filesystem::is_directory(dir, ec))
      return Status::Error(p + ": output directory " + dir.string() + " does not exist");
  }
  return Status::Ok();
}

Status WriteOutputs(const DepthField& depth, const mesh::GridMeshOptions& mesh_options,
                    const std::vector<std::string>& paths) {
  if (Status s = CheckOutputPaths(paths); !s) return s;
  std::vector<std::unique_ptr<AtomicFile>> files;
  std::unique_ptr<Mesh> mesh;
  for (const std::string& p : paths) {
    files.push_back(std::make_unique<AtomicFile>(p));
    const std::string& tmp = files.back()->temp_path();
    const std::string ext = Extension(p);
    Status s = Status::Ok();
    if (ext == ".pcd") {
      s = WriteBytes(tmp, EncodePcd(depth));
    } else if (ext == ".ply") {
      if (!mesh) {
        mesh = std::make_unique<Mesh>();
        mesh::BuildGridMesh(depth, mesh_options, mesh.get());
      }
      s = WriteBytes(tmp, EncodePly(*mesh));
    } else {
      bool ok = false;
      try {
        ok = cv::imwrite(tmp, RenderSurfacePicture(depth));
      } catch (const cv::Exception&) {
        ok = false;
      }
      if (!ok) s = Status::Error("cannot write picture");
    }
    if (!s) return Status::Error(p + ": " + s.message());  // destructors remove every temporary
  }
  for (auto& f : files)
    if (Status s = f->Commit(); !s) return s;
  return Status::Ok();
}

}  // namespace articula::io
