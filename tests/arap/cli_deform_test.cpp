// The `arap deform` tool as a pipeline uses it: outputs, report, exit statuses and messages.
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "arap/generate.hpp"
#include "arap/mesh_io.hpp"
#include "arap/scenario.hpp"
#include "arap/test_support.hpp"

namespace {

// A scenario and its mesh (the built-in tube) in a temporary folder.
struct TubeCase {
  test::TempDir dir;
  std::filesystem::path scenario;
  arap::Scenario s;

  explicit TubeCase(const std::string& extraJson = "") {
    auto tube = arap::makeTube(16, 8);
    EXPECT_TRUE(arap::writeMesh(dir / "tube.obj", tube).ok());
    s = arap::makeBendScenario(tube);
    s.mesh = "tube.obj";
    s.iterations = 5;
    scenario = dir / "tube.json";
    std::string json = arap::toJson(s);
    if (!extraJson.empty()) json = extraJson;
    test::writeText(scenario, json);
  }
  std::string q(const std::filesystem::path& p) const { return "'" + p.string() + "'"; }
};

TEST(CliDeform, WritesMeshAndReport) {
  TubeCase c;
  auto r = test::runCli("deform " + c.q(c.scenario) + " --backend cpu -o " +
                        c.q(c.dir / "out.obj") + " --report " + c.q(c.dir / "report.json"));
  ASSERT_EQ(r.status, 0) << r.err;
  auto out = arap::readMesh(c.dir / "out.obj");
  ASSERT_TRUE(out.ok());
  EXPECT_EQ(out->vertexCount(), arap::makeTube(16, 8).vertexCount());
  auto report = nlohmann::json::parse(test::readText(c.dir / "report.json"));
  for (const char* key : {"vertices", "faces", "free_vertices", "backend", "solver", "factorize_ms",
                          "iterations", "energy"})
    EXPECT_TRUE(report.contains(key)) << key;
  EXPECT_EQ(report["backend"], "cpu");
  // Without --iterations the run goes on until converged (the scenario's 5 do not stop it).
  EXPECT_EQ(report["converged"], true);
  EXPECT_EQ(report["accel"], "lbfgs");
  ASSERT_GT(report["iterations"].size(), 5u);
  int accelerated = 0;
  double previous = 1e300;
  for (const auto& it : report["iterations"]) {
    for (const char* key :
         {"energy", "ms", "local_ms", "global_ms", "accelerated", "uphill", "residual"})
      EXPECT_TRUE(it.contains(key)) << key;
    EXPECT_GE(it["ms"].get<double>(), it["local_ms"].get<double>());
    EXPECT_LE(it["energy"].get<double>(), previous * (1 + 1e-13));
    previous = it["energy"].get<double>();
    accelerated += it["accelerated"].get<bool>();
    EXPECT_FALSE(it["accelerated"].get<bool>() && it["uphill"].get<bool>());
  }
  EXPECT_GT(accelerated, 0);
  // Handles are on their targets in the written file, to full precision.
  const auto& h = c.s.constraints.handles[0];
  const auto tube = arap::makeTube(16, 8);
  for (auto v : h.vertices)
    EXPECT_EQ(out->positions.row(v).transpose(),
              h.transform.apply(tube.positions.row(v).transpose()));
}

TEST(CliDeform, IterationsAndToleranceOptions) {
  TubeCase c;
  auto r = test::runCli("deform " + c.q(c.scenario) +
                        " --backend cpu --iterations 400 --tolerance 1e-4 --report " +
                        c.q(c.dir / "report.json"));
  ASSERT_EQ(r.status, 0) << r.err;
  auto report = nlohmann::json::parse(test::readText(c.dir / "report.json"));
  EXPECT_LT(report["iterations"].size(), 400u);
  EXPECT_EQ(report["converged"], true);
  // --tolerance 0 runs every requested iteration; --accel none takes no accelerated step.
  r = test::runCli("deform " + c.q(c.scenario) +
                   " --backend cpu --iterations 7 --tolerance 0 --accel none --report " +
                   c.q(c.dir / "report.json"));
  ASSERT_EQ(r.status, 0) << r.err;
  report = nlohmann::json::parse(test::readText(c.dir / "report.json"));
  ASSERT_EQ(report["iterations"].size(), 7u);
  EXPECT_EQ(report["converged"], false);
  for (const auto& it : report["iterations"]) EXPECT_EQ(it["accelerated"], false);
  r = test::runCli("deform " + c.q(c.scenario) + " --backend cpu --accel fast");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--accel"), std::string::npos) << r.err;
}

struct BadRun {
  std::string name;
  std::string scenarioJson;  // empty: the good tube scenario
  std::string extraArgs;
  std::string message;
};

class CliDeformBad : public ::testing::TestWithParam<BadRun> {};

TEST_P(CliDeformBad, ExitsTwoWithMessageAndWritesNothing) {
  TubeCase c(GetParam().scenarioJson);
  auto r = test::runCli("deform " + c.q(c.scenario) + " " + GetParam().extraArgs + " -o " +
                        c.q(c.dir / "out.obj") + " --report " + c.q(c.dir / "report.json"));
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(GetParam().message), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(c.dir / "out.obj"));
  EXPECT_FALSE(std::filesystem::exists(c.dir / "report.json"));
}

INSTANTIATE_TEST_SUITE_P(
    Cases, CliDeformBad,
    ::testing::Values(
        BadRun{"index_out_of_range", R"({"mesh":"tube.obj","fixed":[0,99999],"handles":[]})", "",
               "out of range"},
        BadRun{"negative_index", R"({"mesh":"tube.obj","fixed":[-4]})", "", "is negative"},
        BadRun{
            "non_finite",
            R"({"mesh":"tube.obj","fixed":[0],"handles":[{"vertices":[5],"translate":[1,"x",0]}]})",
            "", "must be a number"},
        BadRun{
            "zero_axis",
            R"({"mesh":"tube.obj","fixed":[0],"handles":[{"vertices":[5],"rotate":{"axis":[0,0,0],"degrees":1}}]})",
            "", "axis is zero"},
        BadRun{"unknown_weights", R"({"mesh":"tube.obj","weights":"mean"})", "", "unknown weights"},
        BadRun{"unknown_energy", R"({"mesh":"tube.obj","energy":"elastic"})", "", "unknown energy"},
        BadRun{"no_constraint", R"({"mesh":"tube.obj","fixed":[]})", "",
               "has no fixed or handle vertex"},
        BadRun{"missing_mesh", R"({"mesh":"nothing.obj","fixed":[0]})", "", "not found"},
        BadRun{"broken_json", R"({"mesh":)", "", "invalid JSON"},
        BadRun{"bad_backend", "", "--backend quantum", "unknown backend"},
        BadRun{"bad_option", "", "--frobnicate", "frobnicate"},
        BadRun{"bad_iterations", "", "--iterations -2", "iterations"}),
    [](const auto& param) { return param.param.name; });

TEST(CliDeform, GpuBackendWithoutADeviceIsBadInputAndAutoFallsBack) {
  TubeCase c;
  const std::string noDevice = "ARAP_VULKAN_DEVICE=no-such-device-anywhere";
  auto gpu = test::runCli(
      "deform " + c.q(c.scenario) + " --backend gpu -o " + c.q(c.dir / "gpu.obj"), noDevice);
  EXPECT_EQ(gpu.status, 2) << gpu.err;
  EXPECT_NE(gpu.err.find("error: "), std::string::npos) << gpu.err;
  EXPECT_FALSE(std::filesystem::exists(c.dir / "gpu.obj"));
  auto fallback = test::runCli(
      "deform " + c.q(c.scenario) + " --backend auto --report " + c.q(c.dir / "r.json"), noDevice);
  ASSERT_EQ(fallback.status, 0) << fallback.err;
  EXPECT_EQ(nlohmann::json::parse(test::readText(c.dir / "r.json"))["backend"], "cpu");
}

TEST(CliDeform, MissingScenarioFile) {
  auto r = test::runCli("deform /nonexistent/s.json");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("error: /nonexistent/s.json: cannot open"), std::string::npos) << r.err;
}

TEST(CliDeform, BadOutputExtension) {
  TubeCase c;
  auto r = test::runCli("deform " + c.q(c.scenario) + " -o " + c.q(c.dir / "out.stl"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(".obj or .ply"), std::string::npos) << r.err;
}

TEST(CliDeform, BrokenMeshNamesFileAndLine) {
  TubeCase c;
  test::writeText(c.dir / "tube.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  auto r = test::runCli("deform " + c.q(c.scenario));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("tube.obj:4:"), std::string::npos) << r.err;
}

// `arap bench` on the built-in tube: its report's figures are there, and the limits of the
// runs to convergence hold.
TEST(CliBench, ReportsFiguresAndKeepsToItsLimits) {
  test::TempDir dir;
  const auto out = dir / "bench.json";
  auto r =
      test::runCli("bench --iterations 2 --factorizations 1 --plain-limit 4 --accel-limit 3 -o '" +
                   out.string() + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto report = nlohmann::json::parse(test::readText(out));
  ASSERT_EQ(report.size(), 1u);
  const auto& mesh = report[0];
  for (const char* key : {"factorize_ms", "refactorize_ms", "iteration_ms", "local_ms", "global_ms",
                          "accelerated_iteration_ms", "converge"})
    EXPECT_TRUE(mesh.contains(key)) << key;
  EXPECT_LE(mesh["converge"]["none"]["iterations"].get<int>(), 4);
  EXPECT_LE(mesh["converge"]["accelerated"]["iterations"].get<int>(), 3);
  EXPECT_EQ(mesh["converge"]["accelerated"]["converged"], false);  // 3 iterations are too few
  EXPECT_EQ(test::runCli("bench --accel-limit 0").status, 2);
}

}  // namespace
