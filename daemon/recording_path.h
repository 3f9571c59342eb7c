// Where a control request may record: under the configured record_dir only.
// The request comes from the network, so its path is untrusted: a relative
// name is resolved in record_dir, an absolute one must lie inside it, ".."
// and symbolic links may not lead out, control characters (a newline that
// would forge a log line, a NUL) are refused, and the name ends in .mcap.
#pragma once

#include <cstdint>
#include <string>

#include "pipeline/core/status.h"

namespace articula::daemon {

// The path to record to, absolute. Errors quote the request.
Expected<std::string> ResolveRecordingPath(const std::string& record_dir, const std::string& requested);

// Ok when the file system holding `path` has at least `min_free_mb` free;
// otherwise an error saying how much is free.
Status CheckFreeSpace(const std::string& path, double min_free_mb);

}  // namespace articula::daemon
