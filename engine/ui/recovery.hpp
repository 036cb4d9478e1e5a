#pragma once
// Crash recovery of the editor's autosave, without a window. A running editor holds its
// autosave AUTOSAVE.json through a lock beside it, AUTOSAVE.json.lock, which names its process
// by PID and start time (so that a PID the system has since handed to another program does not
// count as the editor still running). A clean exit removes both. At the next start, an autosave
// whose lock is missing or names a process that is gone was left by a run that ended
// unexpectedly: the editor offers it, and only the user's choice (restore or discard) removes it.
//
// By default each editor autosaves to its own file, TMP/arap-edit-UID/autosave-PID.json, so two
// editors running at once never share one, and an editor offers the newest file there that no
// running editor holds. `arap edit --autosave FILE` uses FILE alone, for both.
#include <ctime>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "arap/result.hpp"
#include "engine/ui/edit_session.hpp"

namespace engine::ui {

/// A process as a lock names it. `start` is the kernel's start time of the process (clock
/// ticks after boot, field 22 of /proc/PID/stat); 0 where it is not known.
struct ProcessId {
  long pid = 0;
  unsigned long long start = 0;
  bool operator==(const ProcessId&) const = default;
};

ProcessId currentProcess();
/// Whether that process still runs: the PID exists, is no zombie, and (where both are known)
/// started when the lock says.
bool isRunning(const ProcessId& process);

/// The lock of an autosave: the same path with ".lock" added.
std::filesystem::path lockPath(const std::filesystem::path& autosave);
/// The process a lock names; nullopt when the lock is missing or not one.
std::optional<ProcessId> readLock(const std::filesystem::path& lock);
/// Writes a lock naming `process`.
arap::Result<void> writeLock(const std::filesystem::path& lock, const ProcessId& process);

/// The per-user folder of default autosaves, TMP/arap-edit-UID, made (mode 0700) when missing.
/// An error when it cannot be made, is not a folder, or belongs to another user.
arap::Result<std::filesystem::path> defaultAutosaveDir();
/// The autosaves in a folder (autosave-*.json), in no particular order.
std::vector<std::filesystem::path> autosavesIn(const std::filesystem::path& dir);

/// An autosave left by a run that did not exit cleanly.
struct LeftAutosave {
  std::filesystem::path path;
  std::string mesh;         // what it was editing: the mesh's file name, or the built-in tube
  std::time_t savedAt = 0;  // when it was last written
  /// "bunny.obj, 2024-12-15 14:03" (local time).
  std::string describe() const;
};

/// Whether `autosave` exists and no running process holds its lock.
bool isLeftBehind(const std::filesystem::path& autosave);
/// The most recently written of `candidates` that is left behind; nullopt when none is.
std::optional<LeftAutosave> findLeftAutosave(std::span<const std::filesystem::path> candidates);

/// Reads an autosave as a document to open: its mesh, settings and edit. The built-in tube,
/// which an autosave keeps in a mesh file beside it, comes back as the tube ("tube.obj"), so
/// that nothing refers to that file once the autosave is gone.
arap::Result<Document> loadAutosave(const std::filesystem::path& autosave);

/// Removes an autosave, the tube's mesh file beside it (only when the autosave names it) and
/// its lock (only when no running process holds it).
arap::Result<void> removeAutosave(const std::filesystem::path& autosave);

/// What an autosave of a session holds; two that compare equal write the same scenario.
struct AutosaveContent {
  EditState state;
  arap::EnergyType energy = arap::EnergyType::Spokes;
  arap::WeightType weights = arap::WeightType::Cotan;
  double srAlpha = 0;
  std::filesystem::path mesh;
  bool operator==(const AutosaveContent&) const = default;
};
AutosaveContent autosaveContent(const EditSession& session);

/// One editor's autosave and the offer of a left-behind one.
class Recovery {
 public:
  /// `explicitPath` empty: this process's own file in the default folder, and the newest
  /// left-behind autosave there offered; else that file for both. Takes the lock of the file
  /// it will write. When another running editor holds it (or the default folder is unusable)
  /// autosave is off and problem() says why.
  static Recovery start(const std::filesystem::path& explicitPath);

  /// Where this editor autosaves; empty when autosave is off.
  const std::filesystem::path& path() const { return path_; }
  const std::string& problem() const { return problem_; }
  /// The autosave to offer, until the user chooses.
  const std::optional<LeftAutosave>& offer() const { return offer_; }
  /// Whether this editor may write its autosave now: not while the offer is its own file and
  /// the user has not chosen.
  bool canWrite() const;

  /// The user restored the offer: `save` writes the editor's state to this editor's own
  /// autosave, and once it has, the offer's files go (unless they are that same file). When
  /// autosave is off or `save` fails, the offer stays on disk, to be offered again.
  arap::Result<void> restored(
      const std::function<arap::Result<void>(const std::filesystem::path&)>& save);
  /// The user discarded the offer: its files go.
  arap::Result<void> discard();
  /// A clean exit: this editor's autosave and its lock go (an offer still waiting for a choice
  /// stays where it is).
  void finish();

 private:
  ProcessId self_;
  std::filesystem::path path_;
  std::string problem_;
  std::optional<LeftAutosave> offer_;
  bool locked_ = false;  // path_'s lock is ours
};

}  // namespace engine::ui
