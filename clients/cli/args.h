// A small command-line reader: --flag VALUE options, repeatable -o, and
// positional arguments, with errors that name the flag.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "pipeline/core/status.h"

namespace articula::cli {

struct Args {
  std::map<std::string, std::vector<std::string>> options;  // flag -> values
  std::vector<std::string> positional;

  bool Has(const std::string& flag) const { return options.count(flag) > 0; }
  std::string Get(const std::string& flag, const std::string& fallback = "") const;
  const std::vector<std::string>& All(const std::string& flag) const;
  Expected<int> GetInt(const std::string& flag, int fallback) const;
  Expected<double> GetDouble(const std::string& flag, double fallback) const;
};

// known: flags that take a value; switches: flags without one. Every flag
// other than the repeatable ones may appear once.
Expected<Args> ParseArgs(int argc, char** argv, int first, const std::vector<std::string>& known,
                         const std::vector<std::string>& switches, const std::vector<std::string>& repeatable);

// A text file's whole content (--text-file); the error names the file.
Expected<std::string> ReadTextFile(const std::string& path);

}  // namespace articula::cli
