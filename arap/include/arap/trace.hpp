#pragma once
// A process-wide trace recorder writing the Chrome trace-event format (JSON), which Perfetto
// (ui.perfetto.dev) and chrome://tracing open. Off by default; while off, a Scope costs one
// relaxed atomic load. Thread-safe: events from any thread go into one list under a mutex, each
// thread on its own track (tid), numbered in the order threads first record.
//
// Usage:
//   arap::trace::start();                               // e.g. when --trace FILE is given
//   {
//     arap::trace::Scope scope("factorize", "solve");   // one span, closed at scope exit
//     ...
//   }
//   arap::trace::nameThread("solver");                  // optional: label this thread's track
//   // Spans measured elsewhere (GPU timestamps) go on a track of their own:
//   const int gpu = arap::trace::track("GPU");
//   arap::trace::complete(gpu, "scene", "gpu", startUs, durationUs);
//   if (auto w = arap::trace::finish("out.json"); !w) ...  // writes, then stops and clears
//
// Times are microseconds on a steady clock since start(). Names and categories are copied,
// so temporaries are fine.
#include <atomic>
#include <chrono>
#include <filesystem>
#include <string>
#include <string_view>

#include "arap/result.hpp"

namespace arap::trace {

namespace detail {
// Process-wide by nature (like a log): any thread may record without being handed an object.
extern std::atomic<bool> recording;
}  // namespace detail

/// True between start() and finish().
inline bool enabled() noexcept {
  return detail::recording.load(std::memory_order_relaxed);
}

/// Starts recording (clearing earlier events); the calling thread's track is named "main".
void start();
/// Stops recording and clears the events without writing them.
void stop();
/// Writes the events recorded so far as JSON ({"traceEvents": [...]}) atomically to `path`,
/// then stops and clears. Without start(), writes nothing and succeeds.
Result<void> finish(const std::filesystem::path& path);
/// The events recorded so far as a JSON document (for tests and for finish()).
std::string toJson();

/// Microseconds since start() on the trace clock; what complete() expects.
double nowUs();
/// The trace clock's reading of a steady_clock time point, in microseconds.
double toUs(std::chrono::steady_clock::time_point t);

/// Names the calling thread's track.
void nameThread(std::string_view name);
/// The calling thread's track id.
int currentTrack();
/// The track (its own tid) labelled `name`, for events with explicit times: made on the first
/// call of a recording, the same id after that; -1 when off.
int track(std::string_view name);
/// A complete event ("ph": "X") on `track`; ignored when off or when track < 0.
void complete(int track, std::string_view name, std::string_view category, double startUs,
              double durationUs);

/// A span from construction to destruction on the calling thread's track.
class Scope {
 public:
  Scope(std::string_view name, std::string_view category);
  ~Scope();
  Scope(const Scope&) = delete;
  Scope& operator=(const Scope&) = delete;

 private:
  std::string name_;
  std::string category_;
  double startUs_ = -1;  // < 0: not recording
};

}  // namespace arap::trace
