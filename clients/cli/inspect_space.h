// `articula inspect SPACE.mcap`: a viseme space summarised (provenance,
// vertices, components and the variance they explain, the phone
// clusters), as text or JSON.
#pragma once

#include <string>

namespace articula::cli {

// True when the file's metadata names it a viseme space (read without
// its chunks, so a multi-gigabyte session is not read to find out).
bool IsVisemeSpaceFile(const std::string& path);

// The exit code: 0, or 2 with one error line on a corrupt file.
int InspectVisemeSpace(const std::string& path, bool json);

}  // namespace articula::cli
