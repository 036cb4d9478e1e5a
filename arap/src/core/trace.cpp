#include "arap/trace.hpp"

#include <map>
#include <mutex>
#include <vector>

#include <nlohmann/json.hpp>

#include "arap/file_io.hpp"

namespace arap::trace {

namespace detail {
std::atomic<bool> recording{false};
}  // namespace detail

namespace {

using Clock = std::chrono::steady_clock;
constexpr int kPid = 1;

struct Event {
  std::string name;
  std::string category;
  char phase = 'X';  // 'X' complete, 'M' metadata (thread_name)
  double ts = 0;
  double dur = 0;
  int tid = 0;
};

struct Recorder {
  std::mutex mutex;
  std::vector<Event> events;
  // Read by toUs() without the mutex; written by start().
  std::atomic<Clock::rep> origin{Clock::now().time_since_epoch().count()};
  int nextTid = 1;
  std::map<std::string, int, std::less<>> tracks;  // named by track()
  // Bumped by start(): a thread's tid from an earlier recording is handed out again.
  unsigned generation = 0;
};

Recorder& recorder() {
  static Recorder r;
  return r;
}

struct ThreadTrack {
  int tid = 0;
  unsigned generation = ~0u;
};
thread_local ThreadTrack tThread;

int threadTidLocked(Recorder& r) {
  if (tThread.generation != r.generation) {
    tThread.tid = r.nextTid++;
    tThread.generation = r.generation;
  }
  return tThread.tid;
}

void pushName(Recorder& r, int tid, std::string_view name) {
  r.events.push_back({"thread_name", std::string(name), 'M', 0, 0, tid});
}

}  // namespace

void start() {
  Recorder& r = recorder();
  std::lock_guard lock(r.mutex);
  r.events.clear();
  r.origin.store(Clock::now().time_since_epoch().count());
  r.nextTid = 1;
  r.tracks.clear();
  ++r.generation;
  pushName(r, threadTidLocked(r), "main");
  detail::recording.store(true);
}

void stop() {
  Recorder& r = recorder();
  std::lock_guard lock(r.mutex);
  detail::recording.store(false);
  r.events.clear();
}

std::string toJson() {
  Recorder& r = recorder();
  nlohmann::json events = nlohmann::json::array();
  events.push_back({{"name", "process_name"},
                    {"ph", "M"},
                    {"pid", kPid},
                    {"tid", 0},
                    {"args", {{"name", "arap"}}}});
  std::lock_guard lock(r.mutex);
  for (const Event& e : r.events) {
    if (e.phase == 'M') {
      events.push_back({{"name", e.name},
                        {"ph", "M"},
                        {"pid", kPid},
                        {"tid", e.tid},
                        {"args", {{"name", e.category}}}});
      // Tracks sort in the order they were made.
      events.push_back({{"name", "thread_sort_index"},
                        {"ph", "M"},
                        {"pid", kPid},
                        {"tid", e.tid},
                        {"args", {{"sort_index", e.tid}}}});
    } else {
      events.push_back({{"name", e.name},
                        {"cat", e.category},
                        {"ph", "X"},
                        {"ts", e.ts},
                        {"dur", e.dur},
                        {"pid", kPid},
                        {"tid", e.tid}});
    }
  }
  return nlohmann::json{{"traceEvents", events}, {"displayTimeUnit", "ms"}}.dump() + "\n";
}

Result<void> finish(const std::filesystem::path& path) {
  if (!enabled()) return {};
  detail::recording.store(false);
  Result<void> written = writeFileAtomically(path, toJson());
  stop();
  return written;
}

double toUs(Clock::time_point t) {
  const Clock::duration sinceOrigin(t.time_since_epoch().count() - recorder().origin.load());
  return std::chrono::duration<double, std::micro>(sinceOrigin).count();
}

double nowUs() {
  return toUs(Clock::now());
}

void nameThread(std::string_view name) {
  if (!enabled()) return;
  Recorder& r = recorder();
  std::lock_guard lock(r.mutex);
  pushName(r, threadTidLocked(r), name);
}

int currentTrack() {
  Recorder& r = recorder();
  std::lock_guard lock(r.mutex);
  return threadTidLocked(r);
}

int track(std::string_view name) {
  if (!enabled()) return -1;
  Recorder& r = recorder();
  std::lock_guard lock(r.mutex);
  if (auto found = r.tracks.find(name); found != r.tracks.end()) return found->second;
  const int tid = r.nextTid++;
  r.tracks.emplace(std::string(name), tid);
  pushName(r, tid, name);
  return tid;
}

void complete(int trackId, std::string_view name, std::string_view category, double startUs,
              double durationUs) {
  if (!enabled() || trackId < 0) return;
  Recorder& r = recorder();
  std::lock_guard lock(r.mutex);
  r.events.push_back({std::string(name), std::string(category), 'X', startUs, durationUs, trackId});
}

Scope::Scope(std::string_view name, std::string_view category) {
  if (!enabled()) return;
  name_ = name;
  category_ = category;
  startUs_ = nowUs();
}

Scope::~Scope() {
  if (startUs_ < 0 || !enabled()) return;
  const double end = nowUs();
  Recorder& r = recorder();
  std::lock_guard lock(r.mutex);
  r.events.push_back(
      {std::move(name_), std::move(category_), 'X', startUs_, end - startUs_, threadTidLocked(r)});
}

}  // namespace arap::trace
