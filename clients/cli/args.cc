#include "clients/cli/args.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace articula::cli {

std::string Args::Get(const std::string& flag, const std::string& fallback) const {
  auto it = options.find(flag);
  return it == options.end() || it->second.empty() ? fallback : it->second.back();
}

const std::vector<std::string>& Args::All(const std::string& flag) const {
  static const std::vector<std::string> kNone;
  auto it = options.find(flag);
  return it == options.end() ? kNone : it->second;
}

Expected<int> Args::GetInt(const std::string& flag, int fallback) const {
  if (!Has(flag)) return fallback;
  const std::string v = Get(flag);
  char* end = nullptr;
  const long n = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || n < -1000000000L || n > 1000000000L)
    return Status::Error(flag + ": expected an integer, got '" + v + "'");
  return static_cast<int>(n);
}

Expected<double> Args::GetDouble(const std::string& flag, double fallback) const {
  if (!Has(flag)) return fallback;
  const std::string v = Get(flag);
  char* end = nullptr;
  const double d = std::strtod(v.c_str(), &end);
  if (v.empty() || *end != '\0' || !std::isfinite(d)) return Status::Error(flag + ": expected a number, got '" + v + "'");
  return d;
}

Expected<Args> ParseArgs(int argc, char** argv, int first, const std::vector<std::string>& known,
                         const std::vector<std::string>& switches, const std::vector<std::string>& repeatable) {
  auto in = [](const std::vector<std::string>& v, const std::string& s) { return std::find(v.begin(), v.end(), s) != v.end(); };
  Args args;
  for (int i = first; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.size() > 1 && a[0] == '-' && !(a.size() > 1 && std::isdigit(static_cast<unsigned char>(a[1])))) {
      if (in(switches, a)) {
        args.options[a].push_back("1");
        continue;
      }
      if (!in(known, a)) return Status::Error("unknown option " + a);
      if (i + 1 >= argc) return Status::Error(a + ": missing value");
      if (args.Has(a) && !in(repeatable, a)) return Status::Error(a + ": given more than once");
      args.options[a].push_back(argv[++i]);
    } else {
      args.positional.push_back(a);
    }
  }
  return args;
}

Expected<std::string> ReadTextFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::Error(path + ": cannot open text file");
  std::stringstream buf;
  buf << in.rdbuf();
  return buf.str();
}

}  // namespace articula::cli
