// Outputs that never leave a half-written file under their final name: the
// writer writes a temporary file beside the target, which is renamed into
// place once complete (an interrupted or failed run leaves the old file, or
// none). Special files (devices such as /dev/stdout, FIFOs) are written
// directly. Any failure throws IoError naming the path and the reason.
#pragma once
#include <functional>
#include <string>

namespace tetvr::io {

void writeAtomically(const std::string& path, const std::function<void(const std::string& target)>& write);

}  // namespace tetvr::io
