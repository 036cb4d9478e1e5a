#include "render.hpp"

#include <span>

#include "arap/mesh_io.hpp"
#include "engine/gpu/context.hpp"
#include "engine/render/offscreen.hpp"
#include "engine/render/render_mesh.hpp"
#include "engine/render/renderer.hpp"

namespace pyarap {

namespace {

// `arap render`'s limit on either side.
constexpr std::uint32_t kMaxSide = 8192;

}  // namespace

arap::Result<void> renderPng(const RenderRequest& request, const std::filesystem::path& path,
                             RenderFailure& failure) {
  namespace r = engine::render;
  failure = RenderFailure::BadInput;
  if (request.width == 0 || request.height == 0 || request.width > kMaxSide ||
      request.height > kMaxSide)
    return arap::makeError("width and height must be between 1 and " + std::to_string(kMaxSide));
  if (arap::lowerExtension(path) != ".png")
    return arap::makeError(path.string() + ": must end in .png");

  failure = RenderFailure::Device;
  engine::gpu::ContextOptions contextOptions;
  contextOptions.deviceName = request.device;
  auto context = engine::gpu::Context::create(contextOptions);
  if (!context)
    return arap::makeError("no Vulkan device to render with: " + context.error().message);
  r::Renderer renderer(**context);
  r::RenderMesh mesh(renderer, request.rest);
  mesh.setPositions(request.pose);
  std::vector<r::VertexFlag> flags(request.rest.vertexCount(), r::VertexFlag::Free);
  for (std::size_t v = 0; v < flags.size() && v < request.flags.size(); ++v)
    flags[v] = static_cast<r::VertexFlag>(request.flags[v]);
  mesh.setFlags(std::span<const r::VertexFlag>(flags));

  // As `arap render`: the rest pose and the deformed one framed together.
  r::Bounds bounds = r::boundsOf(request.rest.positions);
  bounds.extend(r::boundsOf(request.pose));
  r::FrameSettings settings;
  settings.camera = r::homeView(bounds, request.width, request.height);
  settings.showRest = request.showRest;
  r::OffscreenTarget target(renderer, request.width, request.height);
  const r::RgbaImage image = r::renderToImage(renderer, mesh, settings, target);

  failure = RenderFailure::File;
  if (auto written = r::writePng(path, image); !written) return written.error();
  failure = RenderFailure::None;
  return {};
}

}  // namespace pyarap
