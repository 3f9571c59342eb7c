// The subscriber's side of articulad's mesh and status topics
// (proto/articula/stream.proto, docs/FORMATS.md "Meshes and status on the
// wire"): a received multipart message back into its header and mesh, or
// into the daemon's status.
#pragma once

#include <string>
#include <vector>

#include "articula/stream.pb.h"
#include "pipeline/core/mesh.h"
#include "pipeline/core/status.h"

namespace articula::stream {

// [topic "mesh", MeshHeader, vertices, grey?, faces]; the error says what
// does not fit (part count, sizes against the header, face indices out of
// range).
Status DecodeMeshMessage(const std::vector<std::string>& parts, proto::MeshHeader* header, Mesh* mesh);

// [topic "status", DaemonStatus].
Status DecodeStatusMessage(const std::vector<std::string>& parts, proto::DaemonStatus* status);

}  // namespace articula::stream
