#include "arap/convergence.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace arap {

void ConvergenceMonitor::reset() {
  count_ = 0;
  plainCount_ = 0;
  passed_ = 0;
  estimate_ = 0;
  converged_ = false;
  needsPrecision_ = false;
}

bool ConvergenceMonitor::add(double residual, double plainRate) {
  history_[static_cast<std::size_t>(count_ % (kRateSpan + 1))] = residual;
  ++count_;
  if (plainRate >= 0 && plainRate < 1)
    plainRates_[static_cast<std::size_t>(plainCount_++ % kRateSpan)] = plainRate;
  // The rate only from a full span since the last reset (see the header).
  estimate_ = std::numeric_limits<double>::infinity();
  double rate = std::numeric_limits<double>::infinity();
  if (count_ > kRateSpan) {
    const double earlier =
        history_[static_cast<std::size_t>((count_ - 1 - kRateSpan) % (kRateSpan + 1))];
    rate = earlier > 0 ? std::pow(residual / earlier, 1.0 / kRateSpan) : 0.0;
    if (plainCount_ >= kRateSpan)
      rate = std::max(rate, *std::max_element(plainRates_.begin(), plainRates_.end()));
    if (rate < 1) estimate_ = residual / (1 - rate);
  }
  const bool pass = tolerance_ > 0 && (estimate_ <= tolerance_ || residual <= kRoundOff);
  passed_ = pass ? passed_ + 1 : 0;
  converged_ = passed_ >= 2 && count_ >= kMinIterations;
  const bool coarse = precision_ > kRoundOff;
  needsPrecision_ = coarse && tolerance_ > 0 && !converged_ &&
                    (residual <= kPrecisionMargin * precision_ ||
                     (rate >= 1 && std::isfinite(rate) && residual <= kStallMargin * precision_));
  return converged_;
}

}  // namespace arap
