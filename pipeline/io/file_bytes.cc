#include "pipeline/io/file_bytes.h"

#include <fstream>
#include <iterator>

namespace articula::io {

Expected<std::string> ReadFileBytes(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::Error(path + ": cannot open " + what);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return Status::Error(path + ": cannot read " + what);
  return bytes;
}

}  // namespace articula::io
