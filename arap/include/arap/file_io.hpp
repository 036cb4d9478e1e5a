#pragma once
// Reading and writing whole files the way the tools need it for input they do not trust: reads
// refuse anything but a regular file (a FIFO would block, /dev/zero never ends) and anything
// larger than a limit; writes go to temporary files beside their destinations and are renamed
// into place only once every one of them is complete, so a failed run leaves nothing behind.
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "arap/result.hpp"

namespace arap {

/// Scenario and script files are small; this keeps a stray device or a huge file from being
/// read into memory.
inline constexpr std::uintmax_t kMaxScenarioBytes = std::uintmax_t{64} << 20;
/// Meshes may be large, but not larger than this.
inline constexpr std::uintmax_t kMaxMeshBytes = std::uintmax_t{4} << 30;

/// The whole contents of a regular file of at most `maxBytes`. A folder, FIFO, device or socket
/// is refused without being read ("FILE: a folder, not a regular file"), and a FIFO is never
/// opened in a way that could block.
Result<std::string> readRegularFile(const std::filesystem::path& path, std::uintmax_t maxBytes);

/// Refuses a destination that exists and is not a regular file (a folder, a device such as
/// /dev/null, a FIFO, a link to one of those): writing there would replace it.
Result<void> checkDestination(const std::filesystem::path& path);

struct OutputFile {
  std::filesystem::path path;
  std::string contents;
};

/// Writes every file, or none: each goes to a temporary file in its destination's folder, and
/// the temporaries are renamed into place only once all were written and flushed. On failure
/// every temporary is removed and no destination is touched (save when a rename itself fails
/// after an earlier one succeeded, which takes the folder changing under the run). Two entries
/// naming the same file are refused, and so is a destination checkDestination refuses. A
/// destination that is a link to a regular file is written through the link.
Result<void> writeFilesAtomically(const std::vector<OutputFile>& files);

/// Writes `contents` to `path` atomically: a temporary file in the same folder, then rename.
/// Nothing is left behind on failure.
Result<void> writeFileAtomically(const std::filesystem::path& path, std::string_view contents);

/// Installs handlers for SIGINT, SIGTERM and SIGHUP that remove the temporary files of writes in
/// progress, then let the signal end the process as it would have. For programs (the CLI); a
/// library caller keeps its own handlers. A SIGKILL cannot be caught: it can leave a temporary
/// file named ".NAME.tmp-PID-N" beside the destination.
void removeTemporaryFilesOnSignals();

}  // namespace arap
