#include "arap/convergence.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace arap {

void ConvergenceMonitor::reset() {
  count_ = 0;
  passed_ = 0;
  estimate_ = 0;
  converged_ = false;
}

bool ConvergenceMonitor::add(double residual) {
  history_[static_cast<std::size_t>(count_ % (kRateSpan + 1))] = residual;
  ++count_;
  const int span = std::min(count_ - 1, kRateSpan);
  estimate_ = std::numeric_limits<double>::infinity();
  if (span >= 1) {
    const double earlier =
        history_[static_cast<std::size_t>((count_ - 1 - span) % (kRateSpan + 1))];
    const double rate = earlier > 0 ? std::pow(residual / earlier, 1.0 / span) : 0.0;
    if (rate < 1) estimate_ = residual / (1 - rate);
  }
  const bool pass = tolerance_ > 0 && (estimate_ <= tolerance_ || residual <= roundOff_);
  passed_ = pass ? passed_ + 1 : 0;
  converged_ = passed_ >= 2 && count_ >= 3;
  return converged_;
}

}  // namespace arap
