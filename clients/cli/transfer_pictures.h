// `articula transfer --pictures DIR`: the transfer shown. PNGs in DIR:
// - visemes.png: the space's own face (top row) and the target (bottom row)
//   at the same visemes' cores: rest, /aa/, /iy/, /uw/, /f/, /m/;
// - correspondence.png: the target with its own texture, with the space's
//   reference texture carried onto it by the correspondence (where the
//   articulation comes from; filled vertices flat blue), and where its
//   articulation comes from (red: the source, orange: its mirror image,
//   blue: filled between, fading to none), the lip line's copies marked.
// All are written, or none (the directory is created if need be).
#pragma once

#include <string>
#include <vector>

#include "pipeline/core/status.h"
#include "pipeline/model/viseme_space.h"
#include "pipeline/transfer/articulation_transfer.h"

namespace articula::cli {

// The names of the pictures written, in the order above.
Expected<std::vector<std::string>> WriteTransferPictures(const model::VisemeSpace& source,
                                                         const transfer::TransferResult& result,
                                                         const std::string& dir);

}  // namespace articula::cli
