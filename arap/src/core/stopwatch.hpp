#pragma once
// Milliseconds since a steady-clock time point: the library's phase timings.
#include <chrono>

namespace arap::detail {

using Clock = std::chrono::steady_clock;

inline double msSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

}  // namespace arap::detail
