// Interactive frames copy their background from an image drawn once per output extent
// (RendererOptions::cacheBackground). Their pictures must be those of frames that shade the
// background every time, and of full-quality frames where the mesh is not.
#include <algorithm>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "arap/mesh_io.hpp"
#include "arap/test_support.hpp"
#include "engine/gpu/context.hpp"
#include "engine/render/offscreen.hpp"
#include "engine/render/render_mesh.hpp"
#include "engine/render/renderer.hpp"

namespace engine::render {
namespace {

class BackgroundCacheTest : public ::testing::Test {
 protected:
  void SetUp() override {
    gpu::ContextOptions options;
    options.validation = true;
    auto created = gpu::Context::create(options);
    if (!created) GTEST_SKIP() << "no Vulkan device: " << created.error().message;
    context_ = std::move(created.value());
    ARAP_REQUIRE_SHARED();
    auto mesh = arap::readMesh(test::sharedDir() / "meshes" / "armadillo_1k.obj");
    ASSERT_TRUE(mesh.ok());
    mesh_ = std::move(*mesh);
    // A second pose a fifth of the mesh's width to the right: where the first was is
    // background in its frames.
    const Bounds b = boundsOf(mesh_.positions);
    moved_ = mesh_.positions;
    moved_.col(0).array() += 0.2 * (b.max.x - b.min.x);
  }
  void TearDown() override {
    if (context_) {
      EXPECT_EQ(context_->validationMessages(), 0u);
    }
  }

  /// The camera of both poses' frames, at `width` × `height`.
  FrameSettings settings(std::uint32_t width, std::uint32_t height, bool interactive) const {
    Bounds b = boundsOf(mesh_.positions);
    b.extend(boundsOf(moved_));
    FrameSettings s;
    s.camera = homeView(b, width, height);
    s.ssao = false;
    s.interactive = interactive;
    return s;
  }

  /// Rows [first, last] of the screen the mesh may cover in either pose (its bounding box's
  /// corners projected; the box is in front of the eye).
  std::pair<int, int> meshRows(const Camera& camera) const {
    Bounds b = boundsOf(mesh_.positions);
    b.extend(boundsOf(moved_));
    double lo = 1e30, hi = -1e30;
    for (int corner = 0; corner < 8; ++corner) {
      const glm::dvec3 p(corner & 1 ? b.max.x : b.min.x, corner & 2 ? b.max.y : b.min.y,
                         corner & 4 ? b.max.z : b.min.z);
      const double y = camera.project(p).y;
      lo = std::min(lo, y);
      hi = std::max(hi, y);
    }
    return {int(lo) - 1, int(hi) + 1};
  }

  std::unique_ptr<gpu::Context> context_;
  arap::Mesh mesh_;
  arap::Positions moved_;
};

/// Rows `y` of `image` (RGBA8), every pixel.
std::vector<std::uint8_t> rows(const RgbaImage& image, std::initializer_list<std::uint32_t> ys) {
  std::vector<std::uint8_t> out;
  for (std::uint32_t y : ys) {
    const auto begin = image.pixels.begin() + std::ptrdiff_t(y) * image.width * 4;
    out.insert(out.end(), begin, begin + std::ptrdiff_t(image.width) * 4);
  }
  return out;
}

// Against frames that shade the background each time: the same pixels, mesh and all, for a
// first frame (which draws the cache), a second one over it with the mesh elsewhere (the
// cache holds no mesh), in both output formats (a UNORM output encodes sRGB in the shader).
// Against a full-quality frame: the same background in rows the mesh does not reach.
TEST_F(BackgroundCacheTest, InteractiveFramesShowTheShadedBackground) {
  constexpr std::uint32_t kWidth = 160, kHeight = 120;
  for (const vk::Format format : {vk::Format::eR8G8B8A8Srgb, vk::Format::eR8G8B8A8Unorm}) {
    SCOPED_TRACE(vk::to_string(format));
    std::vector<std::vector<RgbaImage>> frames;  // [cached or not][first pose, moved, full]
    for (const bool cached : {true, false}) {
      RendererOptions options;
      options.outputFormat = format;
      options.cacheBackground = cached;
      Renderer renderer(*context_, options);
      RenderMesh mesh(renderer, mesh_);
      OffscreenTarget target(renderer, kWidth, kHeight);
      std::vector<RgbaImage> images;
      mesh.setPositions(mesh_.positions);
      images.push_back(renderToImage(renderer, mesh, settings(kWidth, kHeight, true), target));
      mesh.setPositions(moved_);
      images.push_back(renderToImage(renderer, mesh, settings(kWidth, kHeight, true), target));
      images.push_back(renderToImage(renderer, mesh, settings(kWidth, kHeight, false), target));
      frames.push_back(std::move(images));
    }
    const auto& cached = frames[0];
    const auto& shaded = frames[1];
    EXPECT_EQ(cached[0].pixels, shaded[0].pixels) << "first interactive frame";
    EXPECT_EQ(cached[1].pixels, shaded[1].pixels) << "interactive frame over the cache";
    EXPECT_NE(cached[0].pixels, cached[1].pixels) << "the mesh did not move";
    EXPECT_EQ(cached[2].pixels, shaded[2].pixels) << "full-quality frame";

    const auto [first, last] = meshRows(settings(kWidth, kHeight, true).camera);
    ASSERT_GT(first, 1) << "the mesh reaches the top row";
    ASSERT_LT(last, int(kHeight) - 2) << "the mesh reaches the bottom row";
    const auto background = [&](const RgbaImage& image) {
      return rows(image, {0u, std::uint32_t(first) / 2, kHeight - 1});
    };
    EXPECT_EQ(background(cached[1]), background(cached[2])) << "interactive against full";
    // The gradient is there: the top row is lighter than the bottom one.
    EXPECT_GT(int(cached[1].pixels[4 * (kWidth / 2)]),
              int(cached[1].pixels[4 * ((kHeight - 1) * kWidth + kWidth / 2)]) + 20);
  }
}

// A new output extent (a resized window) gets a background of its own: after frames at
// another size, and back, each interactive frame equals a fresh renderer's shaded one.
TEST_F(BackgroundCacheTest, AResizedOutputGetsABackgroundOfItsSize) {
  Renderer renderer(*context_);
  RenderMesh mesh(renderer, mesh_);
  mesh.setPositions(mesh_.positions);
  RendererOptions shadedOptions;
  shadedOptions.cacheBackground = false;
  Renderer shaded(*context_, shadedOptions);
  RenderMesh shadedMesh(shaded, mesh_);
  shadedMesh.setPositions(mesh_.positions);

  std::vector<std::vector<std::uint8_t>> seen;
  for (auto [w, h] : {std::pair{96u, 64u}, std::pair{72u, 110u}, std::pair{96u, 64u}}) {
    SCOPED_TRACE(testing::Message() << w << " x " << h);
    OffscreenTarget target(renderer, w, h);
    OffscreenTarget shadedTarget(shaded, w, h);
    const FrameSettings s = settings(w, h, true);
    const RgbaImage image = renderToImage(renderer, mesh, s, target);
    EXPECT_EQ(image.pixels, renderToImage(shaded, shadedMesh, s, shadedTarget).pixels);
    // The corner pixels of a full frame at this size are background too.
    FrameSettings full = s;
    full.interactive = false;
    const RgbaImage reference = renderToImage(shaded, shadedMesh, full, shadedTarget);
    for (const std::size_t corner :
         {std::size_t(0), std::size_t(w - 1), std::size_t(h - 1) * w, std::size_t(h) * w - 1})
      for (std::size_t c = 0; c < 4; ++c)
        EXPECT_EQ(image.pixels[4 * corner + c], reference.pixels[4 * corner + c])
            << "corner " << corner;
    seen.push_back(image.pixels);
  }
  EXPECT_EQ(seen[0], seen[2]);
}

}  // namespace
}  // namespace engine::render
