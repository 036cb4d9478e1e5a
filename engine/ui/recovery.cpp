#include "engine/ui/recovery.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>

#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include "arap/file_io.hpp"
#include "arap/scenario.hpp"

namespace engine::ui {

namespace fs = std::filesystem;

namespace {

constexpr std::string_view kPrefix = "autosave-";
constexpr std::string_view kTube = "the built-in tube";

struct ProcessStat {
  char state = '?';
  unsigned long long start = 0;
};

/// State and start time from /proc/PID/stat; nullopt without /proc or the process.
std::optional<ProcessStat> readStat(long pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  if (!in) return std::nullopt;
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  // "PID (COMM) STATE PPID ...": COMM may hold spaces and parentheses, so fields count from
  // the last ')'. starttime is field 22, the 20th after COMM.
  const auto close = text.rfind(')');
  if (close == std::string::npos) return std::nullopt;
  std::istringstream fields(text.substr(close + 1));
  ProcessStat stat;
  std::string skip;
  if (!(fields >> stat.state)) return std::nullopt;
  for (int i = 0; i < 18; ++i)
    if (!(fields >> skip)) return std::nullopt;
  if (!(fields >> stat.start)) return std::nullopt;
  return stat;
}

/// The mesh file an autosave of the built-in tube writes beside itself (EditSession::
/// saveScenario): "STEM_mesh.obj".
std::string tubeMeshName(const fs::path& autosave) {
  return autosave.stem().string() + "_mesh.obj";
}

std::time_t modifiedAt(const fs::path& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 ? st.st_mtime : 0;
}

std::string describeMesh(const fs::path& autosave) {
  auto scenario = arap::loadScenario(autosave);
  if (!scenario) return "an unreadable autosave";
  if (scenario->mesh == tubeMeshName(autosave)) return std::string(kTube);
  return fs::path(scenario->mesh).filename().string();
}

arap::Result<void> removeFile(const fs::path& path) {
  std::error_code ec;
  fs::remove(path, ec);
  if (ec) return arap::makeError(path.string() + ": cannot remove (" + ec.message() + ")");
  return {};
}

}  // namespace

ProcessId currentProcess() {
  ProcessId self;
  self.pid = long(::getpid());
  if (auto stat = readStat(self.pid)) self.start = stat->start;
  return self;
}

bool isRunning(const ProcessId& process) {
  if (process.pid <= 0) return false;  // kill(0 or -N) would ask about a process group
  if (::kill(pid_t(process.pid), 0) != 0 && errno == ESRCH) return false;
  // EPERM: it runs, as another user. A zombie has ended; another start time is another program
  // that was given the PID.
  const auto stat = readStat(process.pid);
  if (!stat) return true;
  if (stat->state == 'Z' || stat->state == 'X') return false;
  return process.start == 0 || stat->start == 0 || process.start == stat->start;
}

fs::path lockPath(const fs::path& autosave) {
  return fs::path(autosave.string() + ".lock");
}

std::optional<ProcessId> readLock(const fs::path& lock) {
  std::error_code ec;
  if (!fs::exists(lock, ec)) return std::nullopt;
  auto text = arap::readRegularFile(lock, 4096);
  if (!text) return std::nullopt;
  ProcessId p;
  char extra = 0;
  if (std::sscanf(text->c_str(), "%ld %llu %c", &p.pid, &p.start, &extra) != 2 || p.pid <= 0)
    return std::nullopt;
  return p;
}

arap::Result<void> writeLock(const fs::path& lock, const ProcessId& process) {
  return arap::writeFileAtomically(
      lock, std::to_string(process.pid) + " " + std::to_string(process.start) + "\n");
}

arap::Result<fs::path> defaultAutosaveDir() {
  std::error_code ec;
  const fs::path base = fs::temp_directory_path(ec);
  if (ec) return arap::makeError("no temporary folder for the autosave (" + ec.message() + ")");
  const fs::path dir = base / ("arap-edit-" + std::to_string(::getuid()));
  if (::mkdir(dir.c_str(), 0700) != 0 && errno != EEXIST)
    return arap::makeError(dir.string() + ": cannot make the autosave folder (" +
                           std::strerror(errno) + ")");
  // A shared temporary folder: someone else's folder (or a link to one) must not take our
  // edits, nor hand us theirs.
  struct stat st {};
  if (::lstat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
    return arap::makeError(dir.string() + ": not a folder");
  if (st.st_uid != ::getuid()) return arap::makeError(dir.string() + ": belongs to another user");
  return dir;
}

std::vector<fs::path> autosavesIn(const fs::path& dir) {
  std::vector<fs::path> found;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.starts_with(kPrefix) && it->path().extension() == ".json" && it->is_regular_file(ec))
      found.push_back(it->path());
  }
  return found;
}

std::string LeftAutosave::describe() const {
  char when[64] = "an unknown time";
  std::tm local{};
  if (savedAt != 0 && ::localtime_r(&savedAt, &local))
    std::strftime(when, sizeof when, "%Y-%m-%d %H:%M", &local);
  return mesh + ", " + when;
}

bool isLeftBehind(const fs::path& autosave) {
  std::error_code ec;
  if (!fs::is_regular_file(autosave, ec)) return false;
  const auto holder = readLock(lockPath(autosave));
  return !holder || !isRunning(*holder);
}

std::optional<LeftAutosave> findLeftAutosave(std::span<const fs::path> candidates) {
  std::optional<LeftAutosave> newest;
  for (const fs::path& path : candidates) {
    if (!isLeftBehind(path)) continue;
    LeftAutosave left{path, describeMesh(path), modifiedAt(path)};
    if (!newest || left.savedAt > newest->savedAt ||
        (left.savedAt == newest->savedAt && left.path < newest->path))
      newest = std::move(left);
  }
  return newest;
}

arap::Result<Document> loadAutosave(const fs::path& autosave) {
  auto doc = readDocument(autosave, {});
  if (!doc) return doc.error();
  if (!doc->constraints) return arap::makeError(autosave.string() + ": not a scenario");
  std::error_code ec;
  const fs::path tube = fs::absolute(autosave).parent_path() / tubeMeshName(autosave);
  if (fs::equivalent(doc->meshPath, tube, ec)) doc->meshPath = "tube.obj";
  return doc;
}

arap::Result<void> removeAutosave(const fs::path& autosave) {
  std::error_code ec;
  if (auto scenario = arap::loadScenario(autosave);
      scenario && scenario->mesh == tubeMeshName(autosave))
    if (auto r = removeFile(autosave.parent_path() / scenario->mesh); !r) return r;
  if (auto r = removeFile(autosave); !r) return r;
  const fs::path lock = lockPath(autosave);
  if (auto holder = readLock(lock); holder && isRunning(*holder)) return {};
  return removeFile(lock);
}

AutosaveContent autosaveContent(const EditSession& session) {
  return {session.state(), session.model().energyType, session.model().weightType,
          session.srAlpha(), session.meshPath()};
}

Recovery Recovery::start(const fs::path& explicitPath) {
  Recovery r;
  r.self_ = currentProcess();
  std::vector<fs::path> candidates;
  if (explicitPath.empty()) {
    auto dir = defaultAutosaveDir();
    if (!dir) {
      r.problem_ = "autosave is off: " + dir.error().message;
      return r;
    }
    // Locks of editors that ended before they had anything to autosave.
    std::error_code ec;
    for (fs::directory_iterator it(*dir, ec), end; !ec && it != end; it.increment(ec)) {
      const fs::path& lock = it->path();
      if (lock.extension() != ".lock" || !lock.filename().string().starts_with(kPrefix)) continue;
      const fs::path autosave = lock.parent_path() / lock.stem();
      const auto holder = readLock(lock);
      std::error_code removeEc;
      if (!fs::exists(autosave, removeEc) && !(holder && isRunning(*holder)))
        fs::remove(lock, removeEc);
    }
    r.path_ = *dir / (std::string(kPrefix) + std::to_string(r.self_.pid) + ".json");
    // This process's own name included: a crashed editor may have had the same PID.
    candidates = autosavesIn(*dir);
  } else {
    r.path_ = fs::absolute(explicitPath);
    if (auto holder = readLock(lockPath(r.path_)); holder && isRunning(*holder)) {
      r.problem_ = "autosave is off: " + r.path_.string() + " belongs to a running editor (PID " +
                   std::to_string(holder->pid) + ")";
      r.path_.clear();
      return r;
    }
    candidates = {r.path_};
  }
  r.offer_ = findLeftAutosave(candidates);
  if (auto w = writeLock(lockPath(r.path_), r.self_); !w) {
    r.problem_ = "autosave is off: " + w.error().message;
    r.path_.clear();
    return r;
  }
  r.locked_ = true;
  return r;
}

bool Recovery::canWrite() const {
  return !path_.empty() && !(offer_ && offer_->path == path_);
}

arap::Result<void> Recovery::restored(
    const std::function<arap::Result<void>(const fs::path&)>& save) {
  if (!offer_) return {};
  const fs::path left = offer_->path;
  offer_.reset();
  if (path_.empty()) return arap::makeError(problem_ + "; the autosave stays at " + left.string());
  if (auto w = save(path_); !w) return w;
  if (left == path_) return {};
  return removeAutosave(left);
}

arap::Result<void> Recovery::discard() {
  if (!offer_) return {};
  const fs::path left = offer_->path;
  offer_.reset();
  return removeAutosave(left);
}

void Recovery::finish() {
  if (path_.empty()) return;
  std::error_code ec;
  // Removed before the lock: an autosave is never without a lock while this editor runs.
  if (canWrite() && fs::exists(path_, ec)) (void)removeAutosave(path_);
  if (locked_) fs::remove(lockPath(path_), ec);
  locked_ = false;
}

}  // namespace engine::ui
