#include "pipeline/io/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace articula::io {

namespace {
std::atomic<unsigned> g_counter{0};
}

AtomicFile::AtomicFile(std::string target) : target_(std::move(target)) {
  const std::filesystem::path p(target_);
  // Built with append: GCC 12 gives a false -Wrestrict on "." + std::string.
  std::string name(1, '.');
  name.append(p.stem().string()).append(".tmp").append(std::to_string(::getpid())).append("-");
  name.append(std::to_string(g_counter++)).append(p.extension().string());
  temp_ = (p.parent_path() / name).string();
}

AtomicFile::AtomicFile(AtomicFile&& other) noexcept
    : target_(std::move(other.target_)), temp_(std::move(other.temp_)), done_(other.done_) {
  other.done_ = true;
}

AtomicFile::~AtomicFile() {
  if (!done_) std::remove(temp_.c_str());
}

Status AtomicFile::Commit() {
  if (std::rename(temp_.c_str(), target_.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(temp_.c_str());
    done_ = true;
    return Status::Error(target_ + ": cannot write (" + why + ")");
  }
  done_ = true;
  return Status::Ok();
}

Status WriteFileAtomically(const std::string& path, const std::string& bytes) {
  AtomicFile file(path);
  {
    std::ofstream out(file.temp_path(), std::ios::binary | std::ios::trunc);
    if (!out) return Status::Error(path + ": cannot create file (" + std::strerror(errno) + ")");
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) return Status::Error(path + ": write failed (" + std::strerror(errno) + ")");
  }
  return file.Commit();
}

}  // namespace articula::io
