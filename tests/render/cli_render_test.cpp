// `arap render` from the outside: bad input exits 2 with one error line; a good one writes a PNG.
#include <set>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "arap/test_support.hpp"
#include "engine/gpu/context.hpp"
#include "engine/render/png.hpp"

namespace {

bool haveVulkanDevice() {
  return !engine::gpu::listDevices().empty();
}

TEST(CliRender, MissingFileExitsTwo) {
  test::TempDir dir;
  const auto r = test::runCli("render '" + (dir / "missing.obj").string() + "' -o '" +
                              (dir / "x.png").string() + "'");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "x.png"));
}

TEST(CliRender, MalformedMeshExitsTwo) {
  test::TempDir dir;
  test::writeText(dir / "bad.obj", "v 0 0 0\nv 1 0 0\nf 1 2 7\n");
  const auto r = test::runCli("render '" + (dir / "bad.obj").string() + "' -o '" +
                              (dir / "x.png").string() + "'");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

TEST(CliRender, BadScenarioAndBadSizeExitTwo) {
  test::TempDir dir;
  test::writeText(dir / "s.json", "{\"name\": 3}");
  EXPECT_EQ(test::runCli("render '" + (dir / "s.json").string() + "'").status, 2);
  ARAP_REQUIRE_SHARED();
  const auto mesh = (test::sharedDir() / "meshes" / "bar1.obj").string();
  EXPECT_EQ(test::runCli("render '" + mesh + "' --width 0").status, 2);
  EXPECT_EQ(test::runCli("render '" + mesh + "' -o '" + (dir / "x.jpg").string() + "'").status, 2);
}

TEST(CliRender, ScenarioToPng) {
  ARAP_REQUIRE_SHARED();
  if (!haveVulkanDevice()) GTEST_SKIP() << "no Vulkan device";
  test::TempDir dir;
  const auto out = dir / "square.png";
  const auto r =
      test::runCli("render '" + (test::sharedDir() / "scenarios" / "square_21_bend.json").string() +
                   "' --iterations 2 --backend cpu --width 160 --height 100 --show-rest -o '" +
                   out.string() + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  auto image = engine::render::readPng(out);
  ASSERT_TRUE(image.ok());
  EXPECT_EQ(image->width, 160u);
  EXPECT_EQ(image->height, 100u);
}

// --trace: CPU spans and the GPU passes on a track of their own; an unwritable trace is bad
// input found before the run.
TEST(CliRender, TraceHoldsCpuSpansAndGpuPasses) {
  ARAP_REQUIRE_SHARED();
  if (!haveVulkanDevice()) GTEST_SKIP() << "no Vulkan device";
  test::TempDir dir;
  const auto mesh = (test::sharedDir() / "meshes" / "bar1.obj").string();
  const auto trace = dir / "trace.json";
  const auto r = test::runCli("render '" + mesh + "' --width 64 --height 40 --timings 2 -o '" +
                              (dir / "x.png").string() + "' --trace '" + trace.string() + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto doc = nlohmann::json::parse(test::readText(trace));
  std::set<std::string> names;
  int gpuTrack = -1;
  for (const auto& e : doc.at("traceEvents")) {
    if (e.at("ph") == "X") names.insert(e.at("name").get<std::string>());
    if (e.at("ph") == "M" && e.at("name") == "thread_name" && e.at("args").at("name") == "GPU")
      gpuTrack = e.at("tid");
  }
  for (const char* name :
       {"render", "load", "frame", "record passes", "GPU frame", "scene", "ssao", "composite"})
    EXPECT_TRUE(names.count(name)) << name;
  EXPECT_GE(gpuTrack, 0);

  const auto bad = test::runCli("render '" + mesh + "' -o '" + (dir / "y.png").string() +
                                "' --trace '" + (dir / "no" / "t.json").string() + "'");
  EXPECT_EQ(bad.status, 2) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "y.png"));
}

}  // namespace
