// Reading a registered sequence (what `articula register` writes,
// docs/FORMATS.md "Registered sequences"): the reference first, each
// registered 3D frame in file order, the common crop last. Messages are
// checked against the reference (array sizes, schema version) so a reader
// never indexes past a short array; foreign or corrupt files fail naming
// the file and what was wrong.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "articula/registration.pb.h"
#include "pipeline/core/status.h"

namespace articula::reg {

struct RegisteredFileCallbacks {
  std::function<Status(const proto::RegistrationReference&)> on_reference;  // once, before any frame
  std::function<Status(const proto::RegisteredFrame&)> on_frame;            // may be empty
  std::function<Status(const proto::RegistrationCrop&)> on_crop;            // once, after the frames
};

struct RegisteredFileSummary {
  uint64_t frames = 0;
  std::map<std::string, std::string> metadata;  // "articula.registration": reference and session paths
  std::string warning;                          // a file cut short: what was lost
};

// Fails on a file that is not a registered sequence, a message that does
// not parse or does not fit the reference, a missing reference or crop,
// or an error returned by a callback (which ends the read).
Expected<RegisteredFileSummary> ReadRegisteredFile(const std::string& path, const RegisteredFileCallbacks& callbacks);

// The metadata and the reference only: the read stops after the
// reference message (the start of the file), so the frames are not read.
struct RegisteredFileHeader {
  std::map<std::string, std::string> metadata;
  proto::RegistrationReference reference;
};
Expected<RegisteredFileHeader> ReadRegisteredHeader(const std::string& path);

// The input sessions a registered file names, in its session_index order.
std::vector<std::string> RegisteredSessions(const std::map<std::string, std::string>& metadata);

}  // namespace articula::reg
