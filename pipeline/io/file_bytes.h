// A file read whole into memory, for parsers that bound every size they
// read by the file's real length.
#pragma once

#include <string>

#include "pipeline/core/status.h"

namespace articula::io {

// Errors: "<path>: cannot open <what>" or "<path>: cannot read <what>".
Expected<std::string> ReadFileBytes(const std::string& path, const std::string& what);

}  // namespace articula::io
