// The viseme space file (docs/FORMATS.md, "Viseme spaces"): one MCAP file
// with protobuf schemas inside (proto/articula/viseme_space.proto), so any
// MCAP reader with protobuf support (Python's mcap-protobuf-support)
// decodes it without Articula's sources. Written whole or not at all.
#pragma once

#include <string>

#include "pipeline/core/status.h"
#include "pipeline/model/viseme_space.h"

namespace articula::model {

Status WriteVisemeSpace(const VisemeSpace& space, const std::string& path);

// Fails naming the file on a file that is not a viseme space, one cut
// short, or messages that do not fit each other (sizes, versions).
Expected<VisemeSpace> ReadVisemeSpace(const std::string& path);

}  // namespace articula::model
