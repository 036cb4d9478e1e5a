// A device lost mid-run, through the fault hook ARAP_FAULT_GPU_FAIL_AFTER: the GPU step throws
// as on a lost device, the solving session goes on with the CPU step and says so once, and
// `arap deform --backend gpu` ends with the CPU's result.
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "arap/generate.hpp"
#include "arap/mesh_io.hpp"
#include "arap/scenario.hpp"
#include "arap/session.hpp"
#include "arap/test_support.hpp"
#include "engine/gpu/gpu_local_step.hpp"
#include "gpu/gpu_test_support.hpp"

namespace {

constexpr const char* kVariable = "ARAP_FAULT_GPU_FAIL_AFTER";

// Sets the hook for the steps made in this scope.
struct FaultHook {
  explicit FaultHook(const char* value) { setenv(kVariable, value, 1); }
  ~FaultHook() { unsetenv(kVariable); }
};

double rmsOverDiagonal(const arap::Positions& a, const arap::Positions& b) {
  return std::sqrt((a - b).rowwise().squaredNorm().mean()) / arap::boundingBoxDiagonal(b);
}

class GpuFallback : public test::GpuTest {
 protected:
  arap::Mesh mesh = arap::makeTube(24, 8);
  arap::Scenario bend = arap::makeBendScenario(mesh);
  arap::ArapModel model =
      arap::buildModel(mesh, arap::WeightType::CotanClamped, arap::EnergyType::Spokes);

  // A GPU local step made under ARAP_FAULT_GPU_FAIL_AFTER=`fits` (the hook is read when the
  // step is made).
  std::unique_ptr<engine::GpuLocalStep> stepFailingAfter(const char* fits) {
    FaultHook hook(fits);
    auto made = engine::GpuLocalStep::create(context(), model);
    EXPECT_TRUE(made.ok()) << made.error().message;
    return made.ok() ? std::move(made.value()) : nullptr;
  }
};

TEST_F(GpuFallback, TheHookThrowsAsALostDeviceAfterNFits) {
  const auto step = stepFailingAfter("2");
  ASSERT_TRUE(step);
  arap::Positions rhs;
  const arap::FitRequest request{.rhs = &rhs};
  step->fit(model.rest.positions, request);
  step->fit(model.rest.positions, request);
  for (int k = 0; k < 2; ++k) {  // a lost device stays lost
    try {
      step->fit(model.rest.positions, request);
      ADD_FAILURE() << "fit " << 3 + k << " did not throw";
    } catch (const vk::DeviceLostError& e) {
      EXPECT_NE(std::string(e.what()).find("ARAP_FAULT_GPU_FAIL_AFTER=2"), std::string::npos)
          << e.what();
    }
  }
}

TEST_F(GpuFallback, ABadHookValueIsNamed) {
  FaultHook hook("3x");
  auto made = engine::GpuLocalStep::create(context(), model);
  ASSERT_FALSE(made.ok());
  EXPECT_EQ(made.error().message,
            "ARAP_FAULT_GPU_FAIL_AFTER='3x': expected a whole number of fits");
}

TEST_F(GpuFallback, TheSessionContinuesOnTheCpu) {
  const auto gpu = stepFailingAfter("4");
  ASSERT_TRUE(gpu);
  arap::Session failing(model, *gpu);
  failing.setConstraints(bend.constraints);
  const auto done = failing.wait();
  ASSERT_TRUE(done.error.empty()) << done.error;
  EXPECT_TRUE(done.converged);
  EXPECT_EQ(done.localStep, "cpu");
  EXPECT_EQ(done.fallback.rfind("GPU local step failed (fault injected by "
                                "ARAP_FAULT_GPU_FAIL_AFTER=4",
                                0),
            0u)
      << done.fallback;
  EXPECT_NE(done.fallback.find("; continuing on the CPU"), std::string::npos) << done.fallback;

  auto cpuStep = arap::makeCpuLocalStep(model);
  arap::Session cpu(model, *cpuStep);
  cpu.setConstraints(bend.constraints);
  const auto reference = cpu.wait();
  ASSERT_TRUE(reference.converged);
  EXPECT_LT(rmsOverDiagonal(*done.positions, *reference.positions), 2 * arap::kDefaultTolerance);
}

// The CLI with the hook: exit 0, the CPU's result, one line saying what happened.
TEST_F(GpuFallback, DeformWithTheHookEndsOnTheCpu) {
  if (std::string(ARAP_CLI).empty()) GTEST_SKIP() << "the arap tool is not built";
  test::TempDir dir;
  ASSERT_TRUE(arap::writeMesh(dir / "tube.obj", mesh).ok());
  arap::Scenario s = bend;
  s.mesh = "tube.obj";
  test::writeText(dir / "tube.json", arap::toJson(s));
  const auto q = [](const std::filesystem::path& p) { return "'" + p.string() + "'"; };
  const std::string common = "deform " + q(dir / "tube.json") + " ";

  auto cpu = test::runCli(common + "--backend cpu -o " + q(dir / "cpu.obj"));
  ASSERT_EQ(cpu.status, 0) << cpu.err;
  auto gpu = test::runCli(
      common + "--backend gpu -o " + q(dir / "gpu.obj") + " --report " + q(dir / "report.json"),
      std::string(kVariable) + "=3");
  ASSERT_EQ(gpu.status, 0) << gpu.err;
  int lines = 0;
  for (std::size_t at = 0; (at = gpu.err.find("continuing on the CPU", at)) != std::string::npos;
       ++at)
    ++lines;
  EXPECT_EQ(lines, 1) << gpu.err;
  EXPECT_NE(gpu.err.find("backend: GPU local step failed (fault injected by "
                         "ARAP_FAULT_GPU_FAIL_AFTER=3"),
            std::string::npos)
      << gpu.err;
  auto report = nlohmann::json::parse(test::readText(dir / "report.json"));
  EXPECT_EQ(report["backend"], "cpu");
  EXPECT_NE(report["backend_fallback"].get<std::string>().find("continuing on the CPU"),
            std::string::npos);
  EXPECT_EQ(report["converged"], true);

  auto a = arap::readMesh(dir / "gpu.obj");
  auto b = arap::readMesh(dir / "cpu.obj");
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_LT(rmsOverDiagonal(a->positions, b->positions), 2 * arap::kDefaultTolerance);
}

// A GPU step that reaches its float round-off before the tolerance hands the solve to the CPU
// step (no error): `--backend gpu` and `--backend cpu` end at the same pose, for spokes and for
// sr_arap, and `arap bench --backend gpu` converges too.
TEST_F(GpuFallback, GpuRunsAreFinishedInDoubleAndMatchTheCpu) {
  if (std::string(ARAP_CLI).empty()) GTEST_SKIP() << "the arap tool is not built";
  test::TempDir dir;
  ASSERT_TRUE(arap::writeMesh(dir / "tube.obj", mesh).ok());
  const auto q = [](const std::filesystem::path& p) { return "'" + p.string() + "'"; };
  for (auto energy : {arap::EnergyType::Spokes, arap::EnergyType::SrArap}) {
    arap::Scenario s = bend;
    s.mesh = "tube.obj";
    s.energy = energy;
    const std::string name = std::string(arap::toString(energy));
    test::writeText(dir / (name + ".json"), arap::toJson(s));
    const std::string common = "deform " + q(dir / (name + ".json")) + " ";
    auto cpu = test::runCli(common + "--backend cpu -o " + q(dir / (name + "_cpu.obj")));
    ASSERT_EQ(cpu.status, 0) << cpu.err;
    auto gpu = test::runCli(common + "--backend gpu -o " + q(dir / (name + "_gpu.obj")) +
                            " --report " + q(dir / (name + ".report.json")));
    ASSERT_EQ(gpu.status, 0) << gpu.err;
    auto report = nlohmann::json::parse(test::readText(dir / (name + ".report.json")));
    EXPECT_EQ(report["converged"], true) << name;
    EXPECT_EQ(report["backend_fallback"], "") << name;
    EXPECT_NE(report["backend_polish"].get<std::string>().find("finished on the CPU"),
              std::string::npos)
        << name << ": " << report["backend_polish"];
    auto a = arap::readMesh(dir / (name + "_gpu.obj"));
    auto b = arap::readMesh(dir / (name + "_cpu.obj"));
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_LT(rmsOverDiagonal(a->positions, b->positions), 1e-6) << name;
  }
  auto bench =
      test::runCli("bench " + q(dir / "tube.obj") +
                   " --backend gpu --iterations 2 --factorizations 1 -o " + q(dir / "bench.json"));
  ASSERT_EQ(bench.status, 0) << bench.err;
  auto figures = nlohmann::json::parse(test::readText(dir / "bench.json"));
  EXPECT_EQ(figures[0]["converge"]["accelerated"]["converged"], true);
  EXPECT_EQ(figures[0]["converge"]["none"]["converged"], true);
}

}  // namespace
