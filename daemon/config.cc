#include "daemon/config.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <type_traits>
#include <functional>
#include <map>

#include <opencv2/core.hpp>

namespace articula::daemon {

namespace {

// The fields, by name: how each is read from a FileNode and from a flag.
struct Field {
  std::function<Status(const cv::FileNode&, Config*)> from_file;
  std::function<Status(const std::string&, Config*)> from_flag;
};

Status Expect(bool ok, const std::string& where, const std::string& what) {
  return ok ? Status::Ok() : Status::Error(where + ": expected " + what);
}

Status ParseDouble(const std::string& s, double* out) {
  try {
    size_t used = 0;
    *out = std::stod(s, &used);
    return used == s.size() ? Status::Ok() : Status::Error("not a number");
  } catch (...) {
    return Status::Error("not a number");
  }
}

template <typename T>
Status SetNumber(double v, T* out) {
  if constexpr (std::is_integral_v<T>) {
    if (v != std::floor(v) || std::abs(v) > 2e9) return Status::Error("an integer");
  }
  *out = static_cast<T>(v);
  return Status::Ok();
}

template <typename T>
Field Number(T Config::*member) {
  const char* what = std::is_integral_v<T> ? "an integer" : "a number";
  return {[member, what](const cv::FileNode& n, Config* c) {
            if (!n.isReal() && !n.isInt()) return Status::Error(what);
            return SetNumber(static_cast<double>(n), &(c->*member));
          },
          [member, what](const std::string& s, Config* c) {
            double v = 0;
            if (!ParseDouble(s, &v)) return Status::Error(what);
            return SetNumber(v, &(c->*member));
          }};
}

Field Text(std::string Config::*member) {
  return {[member](const cv::FileNode& n, Config* c) {
            if (!n.isString()) return Status::Error("a string");
            c->*member = static_cast<std::string>(n);
            return Status::Ok();
          },
          [member](const std::string& s, Config* c) {
            c->*member = s;
            return Status::Ok();
          }};
}

Field Flag(bool Config::*member) {
  return {[member](const cv::FileNode& n, Config* c) {
            if (!n.isInt() || (static_cast<int>(n) != 0 && static_cast<int>(n) != 1)) return Status::Error("0 or 1");
            c->*member = static_cast<int>(n) == 1;
            return Status::Ok();
          },
          [member](const std::string& s, Config* c) {
            if (s != "0" && s != "1") return Status::Error("0 or 1");
            c->*member = s == "1";
            return Status::Ok();
          }};
}

const std::map<std::string, Field>& Fields() {
  static const std::map<std::string, Field> fields = {
      {"rig_id", Text(&Config::rig_id)},
      {"source", Text(&Config::source)},
      {"sim_seconds", Number(&Config::sim_seconds)},
      {"sim_seed", Number(&Config::sim_seed)},
      {"codec", Text(&Config::codec)},
      {"publish_endpoint", Text(&Config::publish_endpoint)},
      {"publish_hwm", Number(&Config::publish_hwm)},
      {"publish_texture", Flag(&Config::publish_texture)},
      {"lossless", Flag(&Config::lossless)},
      {"status_interval_s", Number(&Config::status_interval_s)},
  };
  return fields;
}

// Flag name to field name.
const std::map<std::string, std::string>& FlagNames() {
  static const std::map<std::string, std::string> flags = {
      {"--rig-id", "rig_id"},      {"--source", "source"},          {"--seconds", "sim_seconds"},
      {"--seed", "sim_seed"},      {"--codec", "codec"},            {"--publish", "publish_endpoint"},
      {"--hwm", "publish_hwm"},    {"--texture", "publish_texture"}, {"--lossless", "lossless"},
      {"--status-interval", "status_interval_s"},
  };
  return flags;
}

}  // namespace

Expected<Config> ReadConfig(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) return Status::Error(path + ": no such config file");
  {
    std::ifstream in(path);
    std::string first;
    std::getline(in, first);
    if (first.rfind("%YAML", 0) != 0)
      return Status::Error(path + ": the first line must be %YAML:1.0 (OpenCV's YAML, as deploy/articulad.yaml)");
  }
  Config c;
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ | cv::FileStorage::FORMAT_YAML))
      return Status::Error(path + ": not a readable YAML file");
  } catch (const cv::Exception& e) {
    return Status::Error(path + ": not a YAML file OpenCV can read (" + e.err + ")");
  }
  const cv::FileNode root = fs.root();
  if (!root.isMap()) return Status::Error(path + ": expected a map of fields at the top");
  for (const cv::FileNode& n : root) {
    const std::string key = n.name();
    const auto it = Fields().find(key);
    if (it == Fields().end()) {
      std::string known;
      for (const auto& [name, field] : Fields()) known += (known.empty() ? "" : ", ") + name;
      return Status::Error(path + ": unknown field '" + key + "' (known: " + known + ")");
    }
    if (Status s = it->second.from_file(n, &c); !s) return Status::Error(path + ": field '" + key + "': expected " + s.message());
  }
  return c;
}

Status ApplyFlags(const std::vector<std::string>& flags, Config* config) {
  for (size_t i = 0; i < flags.size(); ++i) {
    const auto it = FlagNames().find(flags[i]);
    if (it == FlagNames().end()) return Status::Error("unknown flag " + flags[i]);
    if (i + 1 >= flags.size()) return Status::Error(flags[i] + ": expected a value");
    if (Status s = Fields().at(it->second).from_flag(flags[i + 1], config); !s)
      return Status::Error(flags[i] + " " + flags[i + 1] + ": expected " + s.message());
    ++i;
  }
  return Status::Ok();
}

Status Validate(const Config& c) {
  if (Status s = Expect(c.source == "sim", "source '" + c.source + "'", "sim (the only source so far)"); !s) return s;
  if (Status s = Expect(c.sim_seconds >= 0, "sim_seconds", ">= 0 (0: endless)"); !s) return s;
  if (Status s = Expect(c.publish_hwm >= 1, "publish_hwm", ">= 1"); !s) return s;
  if (Status s = Expect(!c.publish_endpoint.empty(), "publish_endpoint", "a ZeroMQ endpoint"); !s) return s;
  if (Status s = Expect(c.status_interval_s > 0, "status_interval_s", "> 0"); !s) return s;
  if (Status s = Expect(!c.rig_id.empty(), "rig_id", "a name"); !s) return s;
  return Status::Ok();
}

}  // namespace articula::daemon
