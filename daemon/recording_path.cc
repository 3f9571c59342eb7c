#include "daemon/recording_path.h"

#include <cstdio>
#include <filesystem>
#include <system_error>

#include "pipeline/core/json_string.h"

namespace articula::daemon {

namespace fs = std::filesystem;

Expected<std::string> ResolveRecordingPath(const std::string& record_dir, const std::string& requested) {
  const std::string quoted = "record_start path " + JsonString(requested);
  if (requested.empty()) return Status::Error("record_start: expected a file name (.mcap)");
  for (const char c : requested)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      return Status::Error(quoted + ": control characters (a newline, a NUL) are not allowed in a file name");
  if (fs::path(requested).extension() != ".mcap") return Status::Error(quoted + ": expected a .mcap file name");
  std::error_code ec;
  const fs::path base = fs::weakly_canonical(fs::absolute(record_dir, ec), ec);
  if (ec) return Status::Error("record_dir " + JsonString(record_dir) + ": " + ec.message());
  const fs::path asked(requested);
  const fs::path full = fs::weakly_canonical(asked.is_absolute() ? asked : base / asked, ec);  // symlinks and .. resolved
  if (ec) return Status::Error(quoted + ": " + ec.message());
  const fs::path inside = full.lexically_relative(base);
  if (inside.empty() || *inside.begin() == ".." || inside == ".")
    return Status::Error(quoted + ": outside the recording directory " + JsonString(base.string()) +
                         " (record_dir); give a name in it");
  return full.string();
}

Status CheckFreeSpace(const std::string& path, double min_free_mb) {
  if (min_free_mb <= 0) return Status::Ok();
  std::error_code ec;
  const fs::space_info space = fs::space(fs::path(path).parent_path(), ec);
  if (ec) return Status::Error("cannot tell the free space for " + JsonString(path) + ": " + ec.message());
  const double free_mb = static_cast<double>(space.available) / (1024.0 * 1024.0);
  if (free_mb >= min_free_mb) return Status::Ok();
  char buf[160];
  std::snprintf(buf, sizeof buf, "%.0f MB free where %.0f MB are kept free (record_min_free_mb)", free_mb, min_free_mb);
  return Status::Error("recording to " + JsonString(path) + ": only " + buf);
}

}  // namespace articula::daemon
