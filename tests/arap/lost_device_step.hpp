#pragma once
// A local step that loses its device: the CPU step for its first `failAfter` fits, then a throw
// on every fit, as a GPU step whose device was lost; named and as precise as a GPU step, so that
// a fallback has to change both. Shared by the session's and the editor driver's tests.
#include <atomic>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include "arap/local_step.hpp"

namespace arap::test {

class LostDeviceStep final : public arap::LocalStep {
 public:
  LostDeviceStep(const arap::ArapModel& model, int failAfter)
      : inner_(arap::makeCpuLocalStep(model)), failAfter_(failAfter) {}
  std::string name() const override { return "gpu (test device)"; }
  double precision() const override { return std::numeric_limits<float>::epsilon(); }
  void fit(const arap::Positions& current, const arap::FitRequest& out) override {
    if (++fits > failAfter_) {
      ++failures;
      throw std::runtime_error("device lost");
    }
    inner_->fit(current, out);
  }
  std::atomic<int> fits = 0, failures = 0;

 private:
  std::unique_ptr<arap::LocalStep> inner_;
  int failAfter_;
};

}  // namespace arap::test
