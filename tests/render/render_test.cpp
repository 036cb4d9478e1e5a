// Frames rendered by lavapipe (or whatever device Vulkan offers) with validation on.
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "arap/deformer.hpp"
#include "arap/local_step.hpp"
#include "arap/mesh_io.hpp"
#include "arap/scenario.hpp"
#include "arap/test_support.hpp"
#include "engine/gpu/context.hpp"
#include "engine/render/offscreen.hpp"
#include "engine/render/render_mesh.hpp"
#include "engine/render/renderer.hpp"
#include "image_compare.hpp"

namespace engine::render {
namespace {

constexpr std::uint32_t kGoldenWidth = 200;
constexpr std::uint32_t kGoldenHeight = 125;

struct Deformed {
  arap::Mesh rest;
  arap::Positions pose;
  std::vector<VertexFlag> flags;
};

class RenderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    gpu::ContextOptions options;
    options.validation = true;
    auto created = gpu::Context::create(options);
    if (!created) GTEST_SKIP() << "no Vulkan device: " << created.error().message;
    context_ = std::move(created.value());
  }
  void TearDown() override {
    if (context_) {
      EXPECT_EQ(context_->validationMessages(), 0u);
    }
  }
  /// One frame of `d` by a renderer of its own, made with `options`.
  RgbaImage renderWithOptions(const RendererOptions& options, const Deformed& d,
                              const FrameSettings& settings) {
    Renderer renderer(*context_, options);
    RenderMesh mesh(renderer, d.rest);
    mesh.setPositions(d.pose);
    mesh.setFlags(d.flags);
    OffscreenTarget target(renderer, settings.camera.width, settings.camera.height);
    return renderToImage(renderer, mesh, settings, target);
  }

  std::unique_ptr<gpu::Context> context_;
};

/// A shared scenario deformed on the CPU with a few iterations.
Deformed deformScenario(const std::string& name, int iterations) {
  const auto path = test::sharedDir() / "scenarios" / (name + ".json");
  auto scenario = arap::loadScenario(path);
  EXPECT_TRUE(scenario.ok());
  auto meshPath = arap::resolveMeshPath(*scenario, path, {});
  EXPECT_TRUE(meshPath.ok());
  auto mesh = arap::readMesh(*meshPath);
  EXPECT_TRUE(mesh.ok());
  const arap::ArapModel model = arap::buildModel(*mesh, scenario->weights, scenario->energy);
  auto local = arap::makeCpuLocalStep(model);
  // Plain iterations: the picture is of a fixed number of them, whatever the acceleration does.
  arap::Deformer deformer(model, *local, {.acceleration = arap::Acceleration::None});
  EXPECT_TRUE(deformer.setConstraints(scenario->constraints).ok());
  deformer.run(iterations, 0);
  Deformed d{*mesh, deformer.positions(), std::vector<VertexFlag>(mesh->vertexCount())};
  for (auto v : scenario->constraints.fixed) d.flags[v] = VertexFlag::Fixed;
  for (const auto& h : scenario->constraints.handles)
    for (auto v : h.vertices) d.flags[v] = VertexFlag::Handle;
  return d;
}

FrameSettings homeSettings(const Deformed& d, std::uint32_t w, std::uint32_t h) {
  Bounds b = boundsOf(d.rest.positions);
  b.extend(boundsOf(d.pose));
  FrameSettings s;
  s.camera = homeView(b, w, h);
  return s;
}

RgbaImage renderDeformed(const gpu::Context& context, const Deformed& d,
                         const FrameSettings& settings) {
  Renderer renderer(context);
  RenderMesh mesh(renderer, d.rest);
  mesh.setPositions(d.pose);
  mesh.setFlags(d.flags);
  OffscreenTarget target(renderer, settings.camera.width, settings.camera.height);
  return renderToImage(renderer, mesh, settings, target);
}

const std::uint8_t* pixelAt(const RgbaImage& image, const glm::dvec3& p) {
  const auto x = std::uint32_t(p.x);
  const auto y = std::uint32_t(p.y);
  return &image.pixels[(std::size_t(y) * image.width + x) * 4];
}

TEST_F(RenderTest, GoldenSquareBend) {
  ARAP_REQUIRE_SHARED();
  const Deformed d = deformScenario("square_21_bend", 10);
  const FrameSettings settings = homeSettings(d, kGoldenWidth, kGoldenHeight);
  const RgbaImage image = renderDeformed(*context_, d, settings);
  const std::string problem = test::checkGolden("square_21_bend", image, 1.5, 24);
  EXPECT_TRUE(problem.empty()) << problem;

  // A fixed vertex (row y = 0, middle) shows blue, a handle vertex (top row) orange.
  const auto fixed = pixelAt(image, settings.camera.project(glm::dvec3(
                                        d.pose(10, 0), d.pose(10, 1) + 0.01, d.pose(10, 2))));
  EXPECT_GT(fixed[2], fixed[0] + 40) << "fixed vertex not blue";
  const auto handle = pixelAt(image, settings.camera.project(glm::dvec3(
                                         d.pose(430, 0), d.pose(430, 1) - 0.01, d.pose(430, 2))));
  EXPECT_GT(handle[0], handle[2] + 60) << "handle vertex not orange";
}

TEST_F(RenderTest, GoldenBarBendWithRestOverlay) {
  ARAP_REQUIRE_SHARED();
  const Deformed d = deformScenario("bar1_bend", 10);
  FrameSettings settings = homeSettings(d, kGoldenWidth, kGoldenHeight);
  settings.showRest = true;
  const RgbaImage image = renderDeformed(*context_, d, settings);
  const std::string problem = test::checkGolden("bar1_bend", image, 1.5, 24);
  EXPECT_TRUE(problem.empty()) << problem;
}

TEST_F(RenderTest, BackgroundAroundAndMeshInTheMiddle) {
  ARAP_REQUIRE_SHARED();
  auto mesh = arap::readMesh(test::sharedDir() / "meshes" / "bar1.obj");
  ASSERT_TRUE(mesh.ok());
  Deformed d{*mesh, mesh->positions, std::vector<VertexFlag>(mesh->vertexCount())};
  const FrameSettings settings = homeSettings(d, 96, 64);
  const RgbaImage image = renderDeformed(*context_, d, settings);
  ASSERT_EQ(image.width, 96u);
  ASSERT_EQ(image.height, 64u);
  const auto corner = &image.pixels[0];
  const auto centre = &image.pixels[(32 * 96 + 48) * 4];
  EXPECT_EQ(corner[3], 255);
  EXPECT_GT(int(centre[0]) + centre[1] + centre[2], int(corner[0]) + corner[1] + corner[2] + 60);
}

TEST_F(RenderTest, FramesOfEverySortAreValidationClean) {
  ARAP_REQUIRE_SHARED();
  const Deformed d = deformScenario("square_21_bend", 2);
  Renderer renderer(*context_);
  RenderMesh mesh(renderer, d.rest);
  mesh.setPositions(d.pose);
  mesh.setFlags(d.flags);
  for (auto [w, h] : {std::pair{64u, 48u}, std::pair{33u, 65u}}) {
    OffscreenTarget target(renderer, w, h);
    FrameSettings settings = homeSettings(d, w, h);
    for (int variant = 0; variant < 6; ++variant) {
      settings.ssao = variant != 1;
      settings.showRest = variant == 2 || variant == 5;
      settings.showAoOnly = variant == 3;
      settings.interactive = variant >= 4;  // then back to full frames on the same targets
      const RgbaImage image = renderToImage(renderer, mesh, settings, target);
      EXPECT_EQ(image.pixels.size(), std::size_t(w) * h * 4);
    }
  }
  const PassTimes& t = renderer.lastPassTimes();
  EXPECT_GT(t.scene, 0.0);
  EXPECT_GE(t.ssao, 0.0);
  EXPECT_GT(t.total(), 0.0);
}

// An interactive frame (one sample, no SSAO) shows the same picture, only with harder edges
// (curved silhouettes: axis-aligned edges come out the same with or without MSAA).
TEST_F(RenderTest, InteractiveFrameLooksLikeTheFullOne) {
  ARAP_REQUIRE_SHARED();
  auto read = arap::readMesh(test::sharedDir() / "meshes" / "armadillo_1k.obj");
  ASSERT_TRUE(read.ok());
  const Deformed d{*read, read->positions, std::vector<VertexFlag>(read->vertexCount())};
  Renderer renderer(*context_);
  RenderMesh mesh(renderer, d.rest);
  mesh.setPositions(d.pose);
  mesh.setFlags(d.flags);
  OffscreenTarget target(renderer, kGoldenWidth, kGoldenHeight);
  FrameSettings settings = homeSettings(d, kGoldenWidth, kGoldenHeight);
  settings.ssao = false;
  const RgbaImage full = renderToImage(renderer, mesh, settings, target);
  settings.interactive = true;
  settings.ssao = true;  // ignored in an interactive frame
  const RgbaImage interactive = renderToImage(renderer, mesh, settings, target);
  const test::ImageDifference diff = test::compareImages(full, interactive);
  ASSERT_TRUE(diff.sameSize);
  EXPECT_LT(diff.mean, 2.0);  // only edges differ
  EXPECT_GT(diff.mean, 0.0);  // but they do: no MSAA
}

// An interactive frame draws straight into the output; into a UNORM output (some swapchains)
// its shaders encode sRGB themselves, so both outputs show the same picture, full frames and
// interactive ones alike.
TEST_F(RenderTest, UnormAndSrgbOutputsShowTheSamePicture) {
  ARAP_REQUIRE_SHARED();
  auto read = arap::readMesh(test::sharedDir() / "meshes" / "armadillo_1k.obj");
  ASSERT_TRUE(read.ok());
  const Deformed d{*read, read->positions, std::vector<VertexFlag>(read->vertexCount())};
  for (const bool interactive : {false, true}) {
    std::vector<RgbaImage> images;
    for (const vk::Format format : {vk::Format::eR8G8B8A8Srgb, vk::Format::eR8G8B8A8Unorm}) {
      RendererOptions options;
      options.outputFormat = format;
      FrameSettings settings = homeSettings(d, kGoldenWidth, kGoldenHeight);
      settings.interactive = interactive;
      images.push_back(renderWithOptions(options, d, settings));
    }
    const test::ImageDifference diff = test::compareImages(images[0], images[1]);
    ASSERT_TRUE(diff.sameSize);
    EXPECT_LT(diff.mean, 0.5) << "interactive " << interactive;
    // The mesh is lighter than the background's darkest corner in both: neither is left linear.
    const auto& pixels = images[1].pixels;
    const std::size_t centre =
        (std::size_t(kGoldenHeight / 2) * kGoldenWidth + kGoldenWidth / 2) * 4;
    EXPECT_GT(int(pixels[centre]), 100) << "interactive " << interactive;
  }
}

// The normals pass reads texel views where the mesh fits them and storage buffers where it
// does not (a device with small texel views); both make the same normals, so the same picture.
TEST_F(RenderTest, TexelAndStorageNormalsShowTheSamePicture) {
  ARAP_REQUIRE_SHARED();
  const Deformed d = deformScenario("square_21_bend", 2);
  std::vector<RgbaImage> images;
  for (const bool texel : {true, false}) {
    RendererOptions options;
    options.texelNormals = texel;
    images.push_back(renderWithOptions(options, d, homeSettings(d, kGoldenWidth, kGoldenHeight)));
  }
  EXPECT_EQ(images[0].pixels, images[1].pixels);
}

// Normals are made once per published pose (a still pose under a moving view reuses them),
// and every publish, back to an earlier pose too, is drawn with its own: each frame equals the
// first frame of a mesh made for that pose.
TEST_F(RenderTest, NormalsFollowEachPublishedPose) {
  ARAP_REQUIRE_SHARED();
  const Deformed d = deformScenario("square_21_bend", 2);
  Renderer renderer(*context_);
  OffscreenTarget target(renderer, kGoldenWidth, kGoldenHeight);
  FrameSettings settings = homeSettings(d, kGoldenWidth, kGoldenHeight);
  settings.ssao = false;
  const auto firstFrame = [&](const arap::Positions& pose) {
    RenderMesh fresh(renderer, d.rest);
    fresh.setFlags(d.flags);
    fresh.setPositions(pose);
    return renderToImage(renderer, fresh, settings, target).pixels;
  };
  const auto rest = firstFrame(d.rest.positions);
  const auto bent = firstFrame(d.pose);
  ASSERT_NE(bent, rest);

  RenderMesh mesh(renderer, d.rest);
  mesh.setFlags(d.flags);
  const auto draw = [&](const arap::Positions* pose) {
    if (pose) mesh.setPositions(*pose);
    return renderToImage(renderer, mesh, settings, target).pixels;
  };
  EXPECT_EQ(draw(&d.rest.positions), rest);
  EXPECT_EQ(draw(nullptr), rest);  // no publish: the same normals
  EXPECT_EQ(draw(&d.pose), bent);
  EXPECT_EQ(draw(nullptr), bent);
  EXPECT_EQ(draw(&d.rest.positions), rest);
}

// Two frames in flight: frame N is recorded with the bent pose, then frame N+1's publish (the
// rest pose, flags all fixed) comes before frame N runs on the device. Frame N still draws
// what it was recorded with, and the next frame draws the new publish.
TEST_F(RenderTest, APublishForTheNextFrameLeavesAFrameInFlightItsPose) {
  ARAP_REQUIRE_SHARED();
  const Deformed d = deformScenario("square_21_bend", 2);
  Renderer renderer(*context_);
  OffscreenTarget target(renderer, kGoldenWidth, kGoldenHeight);
  FrameSettings settings = homeSettings(d, kGoldenWidth, kGoldenHeight);
  settings.ssao = false;
  const std::vector<VertexFlag> fixed(d.flags.size(), VertexFlag::Fixed);
  const auto firstFrame = [&](const arap::Positions& pose, const std::vector<VertexFlag>& flags) {
    RenderMesh fresh(renderer, d.rest);
    fresh.setFlags(flags);
    fresh.setPositions(pose);
    return renderToImage(renderer, fresh, settings, target).pixels;
  };
  const auto bent = firstFrame(d.pose, d.flags);
  const auto restFixed = firstFrame(d.rest.positions, fixed);
  ASSERT_NE(bent, restFixed);

  RenderMesh mesh(renderer, d.rest);
  mesh.setFlags(d.flags);
  mesh.setPositions(d.pose);
  context_->submitAndWait([&](const vk::raii::CommandBuffer& cmd) {
    renderer.record(cmd, mesh, settings, target.output());
    target.recordReadback(cmd);
    // Host writes for the next frame, made before this one is submitted.
    mesh.setPositions(d.rest.positions);
    mesh.setFlags(fixed);
  });
  renderer.collectTimings();
  EXPECT_EQ(target.pixels().pixels, bent);
  EXPECT_EQ(renderToImage(renderer, mesh, settings, target).pixels, restFixed);
}

TEST(Png, RoundTrip) {
  test::TempDir dir;
  RgbaImage image{3, 2, {}};
  for (int i = 0; i < 24; ++i) image.pixels.push_back(std::uint8_t(i * 10));
  ASSERT_TRUE(writePng(dir / "x.png", image).ok());
  auto back = readPng(dir / "x.png");
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->width, 3u);
  EXPECT_EQ(back->height, 2u);
  EXPECT_EQ(back->pixels, image.pixels);
  EXPECT_FALSE(readPng(dir / "missing.png").ok());
}

}  // namespace
}  // namespace engine::render
