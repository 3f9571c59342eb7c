#include "clients/cli/picture_files.h"

#include <filesystem>

#include <opencv2/imgcodecs.hpp>

#include "pipeline/io/atomic_file.h"

namespace articula::cli {

namespace fs = std::filesystem;

Expected<std::vector<std::string>> WritePictures(const std::string& dir, const std::vector<Picture>& pictures) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir)) return Status::Error("--pictures " + dir + ": cannot create the directory");
  std::vector<io::AtomicFile> files;
  std::vector<std::string> names;
  for (const Picture& p : pictures) {
    files.emplace_back((fs::path(dir) / p.name).string());
    if (!cv::imwrite(files.back().temp_path(), p.image)) return Status::Error("--pictures " + dir + ": cannot write " + p.name);
    names.push_back(p.name);
  }
  for (io::AtomicFile& f : files)
    if (Status s = f.Commit(); !s) return s;
  return names;
}

}  // namespace articula::cli
