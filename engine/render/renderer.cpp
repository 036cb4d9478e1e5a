#include "engine/render/renderer.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>

#include <glm/gtc/type_ptr.hpp>

#include "arap/trace.hpp"
#include "engine/render/render_internal.hpp"
#include "render_shared.h"

namespace engine::render {

namespace {

using Usage = vk::ImageUsageFlagBits;

vk::raii::Framebuffer makeFramebuffer(const vk::raii::Device& device, vk::RenderPass pass,
                                      std::span<const vk::ImageView> views, vk::Extent2D extent) {
  return {device, vk::FramebufferCreateInfo({}, pass, views, extent.width, extent.height, 1)};
}

// Linear background gradient, top to bottom.
constexpr glm::vec4 kBackgroundTop(0.33f, 0.37f, 0.44f, 1.0f);
constexpr glm::vec4 kBackgroundBottom(0.045f, 0.05f, 0.06f, 1.0f);
// Rest-pose wireframe: everywhere, then again where not hidden by the surface.
constexpr glm::vec4 kWireHiddenColor(0.05f, 0.30f, 0.95f, 0.12f);
constexpr glm::vec4 kWireColor(0.05f, 0.30f, 0.95f, 0.25f);
// The current mesh's edges: dark, half covering, so that they read on every vertex colour.
constexpr glm::vec4 kPoseWireColor(0.0f, 0.0f, 0.0f, 0.5f);

glm::vec4 projectionParameters(const Camera& camera) {
  const glm::dmat4 p = camera.projection();
  return {float(p[0][0]), float(p[1][1]), float(p[2][2]), float(p[3][2])};
}

}  // namespace

FrameTargets::FrameTargets(const Renderer::Impl& r, vk::Extent2D size)
    : extent(size),
      aoExtent((size.width + 1) / 2, (size.height + 1) / 2),
      colorMs(r.context,
              {size, kSceneColorFormat, Usage::eColorAttachment | Usage::eTransientAttachment,
               r.options.samples}),
      depthMs(r.context, {size, kDepthFormat, Usage::eDepthStencilAttachment | Usage::eSampled,
                          r.options.samples, vk::ImageAspectFlagBits::eDepth}),
      colorResolved(r.context,
                    {size, kSceneColorFormat, Usage::eColorAttachment | Usage::eSampled}),
      aoA(r.context, {aoExtent, kAoFormat, Usage::eColorAttachment | Usage::eSampled}),
      aoB(r.context, {aoExtent, kAoFormat, Usage::eColorAttachment | Usage::eSampled}) {
  const auto& device = r.context.device();
  const std::array sceneViews{colorMs.view(), depthMs.view(), colorResolved.view()};
  sceneFramebuffer = makeFramebuffer(device, *r.scenePass, sceneViews, extent);
  const std::array a{aoA.view()};
  const std::array b{aoB.view()};
  ssaoFramebuffer = makeFramebuffer(device, *r.aoPass, a, aoExtent);
  blurHFramebuffer = makeFramebuffer(device, *r.aoPass, b, aoExtent);
  blurVFramebuffer = makeFramebuffer(device, *r.aoPass, a, aoExtent);

  const vk::DescriptorPoolSize poolSize(vk::DescriptorType::eCombinedImageSampler, 4 * 3);
  pool = vk::raii::DescriptorPool(
      device, vk::DescriptorPoolCreateInfo(vk::DescriptorPoolCreateFlagBits::eFreeDescriptorSet, 4,
                                           poolSize));
  const std::array layouts{*r.postSetLayout, *r.postSetLayout, *r.postSetLayout, *r.postSetLayout};
  auto sets = vk::raii::DescriptorSets(device, vk::DescriptorSetAllocateInfo(*pool, layouts));
  ssaoSet = std::move(sets[0]);
  blurHSet = std::move(sets[1]);
  blurVSet = std::move(sets[2]);
  compositeSet = std::move(sets[3]);

  // Each set names three images; bindings a pass does not read still point at an image that
  // is not its attachment.
  const auto write = [&](const vk::raii::DescriptorSet& set, vk::ImageView in0, vk::ImageView in1) {
    const vk::ImageLayout layout = vk::ImageLayout::eShaderReadOnlyOptimal;
    const std::array infos{vk::DescriptorImageInfo(*r.sampler, in0, layout),
                           vk::DescriptorImageInfo(*r.linearSampler, in1, layout),
                           vk::DescriptorImageInfo(*r.sampler, depthMs.view(), layout)};
    std::array<vk::WriteDescriptorSet, 3> writes;
    for (std::uint32_t i = 0; i < 3; ++i)
      writes[i] =
          vk::WriteDescriptorSet(*set, i, 0, vk::DescriptorType::eCombinedImageSampler, infos[i]);
    device.updateDescriptorSets(writes, {});
  };
  write(ssaoSet, aoB.view(), aoB.view());
  write(blurHSet, aoA.view(), aoA.view());
  write(blurVSet, aoB.view(), aoB.view());
  write(compositeSet, colorResolved.view(), aoA.view());
}

Renderer::Renderer(const gpu::Context& context, const RendererOptions& options)
    : impl_(std::make_unique<Impl>(context, options)) {
  assert(options.samples != vk::SampleCountFlagBits::e1 && options.framesInFlight > 0);
}

Renderer::~Renderer() = default;

const gpu::Context& Renderer::context() const {
  return impl_->context;
}
const RendererOptions& Renderer::options() const {
  return impl_->options;
}
vk::RenderPass Renderer::finalRenderPass() const {
  return *impl_->finalPass;
}
const PassTimes& Renderer::lastPassTimes() const {
  return impl_->last;
}

namespace {

OutputTarget makeOutputTarget(const Renderer::Impl& r, vk::ImageView view, vk::Extent2D extent,
                              vk::Image image) {
  Image depth(r.context,
              {extent, kDepthFormat, Usage::eDepthStencilAttachment | Usage::eTransientAttachment,
               vk::SampleCountFlagBits::e1, vk::ImageAspectFlagBits::eDepth});
  const std::array views{view, depth.view()};
  auto framebuffer = makeFramebuffer(r.context.device(), *r.finalPass, views, extent);
  return {std::move(depth), std::move(framebuffer), extent, image};
}

}  // namespace

OutputTarget Renderer::createOutputTarget(vk::ImageView view, vk::Extent2D extent,
                                          vk::Image image) const {
  return makeOutputTarget(*impl_, view, extent, image);
}

// Its framebuffer is one of finalPass (compatible with backgroundPass, which draws into it).
BackgroundCache::BackgroundCache(const Renderer::Impl& r, vk::Extent2D extent)
    : image(r.context,
            {extent, r.options.outputFormat, Usage::eColorAttachment | Usage::eTransferSrc}),
      target(makeOutputTarget(r, image.view(), extent, {})) {}

namespace {

// Normals, unless they are those of the positions drawn (a still pose under a moving view, a
// frame at rest). Positions may come from a compute or transfer write earlier in the queue;
// the previous frame's vertex fetches of the normals must finish before they are rewritten.
void recordNormals(const vk::raii::CommandBuffer& cmd, RenderMesh::Impl& m, vk::Buffer positions) {
  using S = vk::PipelineStageFlagBits;
  using A = vk::AccessFlagBits;
  if (m.normalsOfVersion != m.mesh.version()) {
    m.normalsOfVersion = m.mesh.version();
    const vk::MemoryBarrier before(A::eShaderWrite | A::eTransferWrite,
                                   A::eShaderRead | A::eShaderWrite | A::eVertexAttributeRead);
    cmd.pipelineBarrier(S::eComputeShader | S::eTransfer | S::eVertexInput,
                        S::eComputeShader | S::eVertexInput, {}, before, {}, {});
    const auto& normals = m.normalsPass();
    cmd.bindPipeline(vk::PipelineBindPoint::eCompute, *normals.pipeline);
    cmd.bindDescriptorSets(vk::PipelineBindPoint::eCompute, *normals.layout, 0,
                           m.normalsSet(positions), {});
    const shader::NormalsPush push{glm::uvec4(m.vertexCount, 0, 0, 0)};
    cmd.pushConstants<shader::NormalsPush>(*normals.layout, vk::ShaderStageFlagBits::eCompute, 0,
                                           push);
    cmd.dispatch((m.vertexCount + shader::kNormalsGroupSize - 1) / shader::kNormalsGroupSize, 1, 1);
    const vk::MemoryBarrier after(A::eShaderWrite, A::eVertexAttributeRead);
    cmd.pipelineBarrier(S::eComputeShader, S::eVertexInput, {}, after, {}, {});
  }
}

// Copies the cached background into the output, first drawing it into the cache if this is
// the cache's first frame; leaves the output in the transfer-destination layout overPass loads
// from. The output's old contents are dropped: the waits before the layout change are for the
// previous writes (an image just acquired from a swapchain waits at colour output) and reads
// (a readback copy) of the output.
void copyBackground(const vk::raii::CommandBuffer& cmd, const Renderer::Impl& r,
                    BackgroundCache& cache, const OutputTarget& output,
                    const shader::PostPush& post) {
  using S = vk::PipelineStageFlagBits;
  using A = vk::AccessFlagBits;
  const vk::Extent2D extent = output.extent();
  if (!cache.drawn) {
    const std::array<vk::ClearValue, 2> clears{vk::ClearColorValue{},
                                               vk::ClearDepthStencilValue(1.0f, 0)};
    cmd.beginRenderPass(vk::RenderPassBeginInfo(*r.backgroundPass, cache.target.framebuffer(),
                                                {{0, 0}, extent}, clears),
                        vk::SubpassContents::eInline);
    cmd.setViewport(0, vk::Viewport(0, 0, float(extent.width), float(extent.height), 0, 1));
    cmd.setScissor(0, vk::Rect2D({0, 0}, extent));
    cmd.bindPipeline(vk::PipelineBindPoint::eGraphics, *r.background);
    cmd.pushConstants<shader::PostPush>(*r.postLayout, vk::ShaderStageFlagBits::eFragment, 0, post);
    cmd.draw(3, 1, 0, 0);
    cmd.endRenderPass();  // its dependency makes the cache visible to the copies that follow
    cache.drawn = true;
  }
  const vk::ImageSubresourceRange range(vk::ImageAspectFlagBits::eColor, 0, 1, 0, 1);
  const vk::ImageMemoryBarrier toCopy(A::eColorAttachmentWrite, A::eTransferWrite,
                                      vk::ImageLayout::eUndefined,
                                      vk::ImageLayout::eTransferDstOptimal, VK_QUEUE_FAMILY_IGNORED,
                                      VK_QUEUE_FAMILY_IGNORED, output.copyDestination(), range);
  cmd.pipelineBarrier(S::eColorAttachmentOutput | S::eTransfer, S::eTransfer, {}, {}, {}, toCopy);
  const vk::ImageSubresourceLayers layers(vk::ImageAspectFlagBits::eColor, 0, 0, 1);
  const vk::ImageCopy region(layers, {0, 0, 0}, layers, {0, 0, 0}, vk::Extent3D(extent, 1));
  cmd.copyImage(cache.image.image(), vk::ImageLayout::eTransferSrcOptimal, output.copyDestination(),
                vk::ImageLayout::eTransferDstOptimal, region);
}

}  // namespace

void Renderer::record(const vk::raii::CommandBuffer& cmd, const RenderMesh& mesh,
                      const FrameSettings& settings, const OutputTarget& output,
                      std::uint32_t frameSlot, const OverlayRecorder& overlay) {
  arap::trace::Scope traceScope("record passes", "render");
  Impl& r = *impl_;
  RenderMesh::Impl& m = mesh.impl();
  assert(frameSlot < r.timers.size());
  // The device's clock is not calibrated against the trace's: a traced GPU frame is placed at
  // the time it was recorded (its submission follows at once), or after the previous one.
  r.traced[frameSlot].recordedUs = arap::trace::enabled() ? arap::trace::nowUs() : -1.0;
  const vk::Extent2D extent = output.extent();
  if (!r.targets || r.targets->extent != extent) {
    if (r.targets) r.context.device().waitIdle();
    r.targets.reset();
    r.targets = std::make_unique<FrameTargets>(r, extent);
  }
  FrameTargets& t = *r.targets;
  const auto& timer = r.timers[frameSlot];
  using S = vk::PipelineStageFlagBits;
  using A = vk::AccessFlagBits;

  timer.reset(cmd);
  timer.write(cmd, 0, S::eTopOfPipe);

  if (t.fresh) {
    // The composite's set names the AO image even in frames without SSAO.
    std::array<vk::ImageMemoryBarrier, 2> barriers;
    const std::array images{t.aoA.image(), t.aoB.image()};
    for (std::size_t i = 0; i < 2; ++i)
      barriers[i] = vk::ImageMemoryBarrier(
          {}, A::eShaderRead, vk::ImageLayout::eUndefined, vk::ImageLayout::eShaderReadOnlyOptimal,
          VK_QUEUE_FAMILY_IGNORED, VK_QUEUE_FAMILY_IGNORED, images[i],
          vk::ImageSubresourceRange(vk::ImageAspectFlagBits::eColor, 0, 1, 0, 1));
    cmd.pipelineBarrier(S::eTopOfPipe, S::eFragmentShader, {}, {}, {}, barriers);
    t.fresh = false;
  }

  // The host buffers this frame reads: publishes from now on write others (gpu::UploadRing),
  // so a frame still in flight keeps the pose and flags it was recorded with.
  const vk::Buffer positions = m.mesh.positionsForFrame().handle();
  const vk::Buffer flags = m.flags.forFrame().handle();
  recordNormals(cmd, m, positions);
  timer.write(cmd, 1);

  const Camera& camera = settings.camera;
  const glm::vec4 proj = projectionParameters(camera);
  const auto setViewport = [&](vk::Extent2D e) {
    cmd.setViewport(0, vk::Viewport(0, 0, float(e.width), float(e.height), 0, 1));
    cmd.setScissor(0, vk::Rect2D({0, 0}, e));
  };

  const bool interactive = settings.interactive;
  // The SSAO shader rebuilds view-space positions with a perspective projection's depth; an
  // orthographic view (a planar mesh, which has nothing to occlude anyway) goes without it.
  const bool ssao = settings.ssao && !interactive && !camera.orthographic;
  r.traced[frameSlot].ssao = ssao;
  const std::array<vk::ClearValue, 2> clears{
      vk::ClearColorValue(std::array{0.0f, 0.0f, 0.0f, 0.0f}), vk::ClearDepthStencilValue(1.0f, 0)};

  // The mesh, then the wireframes asked for, with the pipelines of the pass being recorded.
  const auto drawMesh = [&](const Impl::MeshPipelines& pipelines) {
    const glm::vec4 clipW = camera.orthographic ? glm::vec4(0, 1, 0, 0) : glm::vec4(-1, 0, 0, 0);
    shader::MeshPush push{glm::mat4(camera.view()), proj, kWireColor, clipW};
    const auto stages = vk::ShaderStageFlagBits::eVertex | vk::ShaderStageFlagBits::eFragment;
    const vk::Pipeline meshPipeline = !m.closed  ? *pipelines.mesh
                                      : m.inward ? *pipelines.inwardMesh
                                                 : *pipelines.closedMesh;
    cmd.bindPipeline(vk::PipelineBindPoint::eGraphics, meshPipeline);
    cmd.pushConstants<shader::MeshPush>(*r.meshLayout, stages, 0, push);
    const std::array buffers{positions, m.normals.handle(), flags};
    const std::array<vk::DeviceSize, 3> offsets{0, 0, 0};
    cmd.bindVertexBuffers(0, buffers, offsets);
    cmd.bindIndexBuffer(m.triangles.handle(), 0, vk::IndexType::eUint32);
    cmd.drawIndexed(3 * m.triangleCount, 1, 0, 0, 0);
    if (settings.showWire && m.edgeCount > 0) {
      cmd.bindVertexBuffers(0, positions, vk::DeviceSize(0));
      cmd.bindIndexBuffer(m.edges.handle(), 0, vk::IndexType::eUint32);
      push.wireColor = kPoseWireColor;
      cmd.bindPipeline(vk::PipelineBindPoint::eGraphics, *pipelines.wire);
      cmd.pushConstants<shader::MeshPush>(*r.meshLayout, stages, 0, push);
      cmd.drawIndexed(2 * m.edgeCount, 1, 0, 0, 0);
    }
    if (settings.showRest && m.edgeCount > 0) {
      cmd.bindVertexBuffers(0, m.restPositions.handle(), vk::DeviceSize(0));
      cmd.bindIndexBuffer(m.edges.handle(), 0, vk::IndexType::eUint32);
      push.wireColor = kWireHiddenColor;
      cmd.bindPipeline(vk::PipelineBindPoint::eGraphics, *pipelines.wireHidden);
      cmd.pushConstants<shader::MeshPush>(*r.meshLayout, stages, 0, push);
      cmd.drawIndexed(2 * m.edgeCount, 1, 0, 0, 0);
      push.wireColor = kWireColor;
      cmd.bindPipeline(vk::PipelineBindPoint::eGraphics, *pipelines.wire);
      cmd.pushConstants<shader::MeshPush>(*r.meshLayout, stages, 0, push);
      cmd.drawIndexed(2 * m.edgeCount, 1, 0, 0, 0);
    }
  };

  const double aoRadius =
      settings.aoRadius > 0 ? settings.aoRadius : 0.08 * glm::length(camera.eye - camera.target);
  shader::PostPush post{};
  post.proj = proj;
  post.extent = glm::vec4(extent.width, extent.height, t.aoExtent.width, t.aoExtent.height);
  post.ao = glm::vec4(float(aoRadius), float(0.03 * aoRadius), settings.aoStrength, 0.0f);
  post.backgroundTop = kBackgroundTop;
  post.backgroundBottom = kBackgroundBottom;
  post.mode = glm::uvec4(0);

  if (interactive) {
    // One pass into the output: background, mesh and the overlay. Its timestamps come after
    // the pass: inside one, a binning rasteriser (lavapipe's) may take them at any point of
    // its work, and a pass of its own for the overlay cost lavapipe more than the overlay.
    // The background is copied in where the output allows: it only changes with the extent.
    const bool copied = r.options.cacheBackground && output.copyDestination();
    if (copied) {
      if (!t.background) t.background.emplace(r, extent);
      copyBackground(cmd, r, *t.background, output, post);
    }
    cmd.beginRenderPass(vk::RenderPassBeginInfo(copied ? *r.overPass : *r.finalPass,
                                                output.framebuffer(), {{0, 0}, extent}, clears),
                        vk::SubpassContents::eInline);
    setViewport(extent);
    if (!copied) {
      cmd.bindPipeline(vk::PipelineBindPoint::eGraphics, *r.background);
      cmd.pushConstants<shader::PostPush>(*r.postLayout, vk::ShaderStageFlagBits::eFragment, 0,
                                          post);
      cmd.draw(3, 1, 0, 0);
    }
    drawMesh(r.direct);
    if (overlay) overlay(cmd);
    cmd.endRenderPass();
    for (std::uint32_t slot = 2; slot < kTimestampCount; ++slot) timer.write(cmd, slot);
    return;
  }

  // Scene: multisampled and resolved.
  cmd.beginRenderPass(
      vk::RenderPassBeginInfo(*r.scenePass, *t.sceneFramebuffer, {{0, 0}, extent}, clears),
      vk::SubpassContents::eInline);
  setViewport(extent);
  drawMesh(r.scene);
  cmd.endRenderPass();
  timer.write(cmd, 2);

  const auto fullscreen = [&](vk::RenderPass pass, vk::Framebuffer framebuffer, vk::Extent2D e,
                              vk::Pipeline pipeline, const vk::raii::DescriptorSet& set,
                              const OverlayRecorder* extra) {
    cmd.beginRenderPass(vk::RenderPassBeginInfo(pass, framebuffer, {{0, 0}, e}, clears),
                        vk::SubpassContents::eInline);
    setViewport(e);
    cmd.bindPipeline(vk::PipelineBindPoint::eGraphics, pipeline);
    cmd.bindDescriptorSets(vk::PipelineBindPoint::eGraphics, *r.postLayout, 0, *set, {});
    cmd.pushConstants<shader::PostPush>(*r.postLayout, vk::ShaderStageFlagBits::eFragment, 0, post);
    cmd.draw(3, 1, 0, 0);
    if (extra && *extra) (*extra)(cmd);
    cmd.endRenderPass();
  };

  if (ssao) {
    fullscreen(*r.aoPass, *t.ssaoFramebuffer, t.aoExtent, *r.ssaoPipeline, t.ssaoSet, nullptr);
    timer.write(cmd, 3);
    post.mode.x = 0;
    fullscreen(*r.aoPass, *t.blurHFramebuffer, t.aoExtent, *r.blurPipeline, t.blurHSet, nullptr);
    post.mode.x = 1;
    fullscreen(*r.aoPass, *t.blurVFramebuffer, t.aoExtent, *r.blurPipeline, t.blurVSet, nullptr);
    timer.write(cmd, 4);
  } else {
    timer.write(cmd, 3);
    timer.write(cmd, 4);
  }

  const Impl::Composite kind = !ssao                 ? Impl::Composite::Plain
                               : settings.showAoOnly ? Impl::Composite::AoOnly
                                                     : Impl::Composite::WithAo;
  fullscreen(*r.finalPass, output.framebuffer(), extent, *r.composite[kind], t.compositeSet,
             &overlay);
  timer.write(cmd, 5);
}

namespace {

/// The passes of one frame on the trace's "GPU" track, from the timestamps `ms` (since slot 0).
void traceGpuPasses(Renderer::Impl& r, std::uint32_t frameSlot, const std::vector<double>& ms) {
  const Renderer::Impl::TracedFrame frame = r.traced[frameSlot];
  const double recorded = frame.recordedUs;
  r.traced[frameSlot].recordedUs = -1.0;
  if (recorded < 0 || !arap::trace::enabled() || ms.size() != kTimestampCount) return;
  const int track = arap::trace::track("GPU");
  const double start = std::max(recorded, r.gpuEndUs);
  constexpr std::array<const char*, kTimestampCount - 1> kNames{"normals", "scene", "ssao", "blur",
                                                                "composite"};
  arap::trace::complete(track, "GPU frame", "gpu", start, 1e3 * ms.back());
  for (std::uint32_t i = 0; i + 1 < kTimestampCount; ++i)
    if ((frame.ssao || (i != 2 && i != 3)) && ms[i + 1] > ms[i])
      arap::trace::complete(track, kNames[i], "gpu", start + 1e3 * ms[i],
                            1e3 * (ms[i + 1] - ms[i]));
  r.gpuEndUs = start + 1e3 * ms.back();
}

}  // namespace

PassTimes Renderer::collectTimings(std::uint32_t frameSlot) {
  assert(frameSlot < impl_->timers.size());
  const std::vector<double> ms = impl_->timers[frameSlot].readMilliseconds();
  PassTimes times;
  if (ms.size() == kTimestampCount) {
    times.normals = ms[1] - ms[0];
    times.scene = ms[2] - ms[1];
    times.ssao = ms[3] - ms[2];
    times.blur = ms[4] - ms[3];
    times.composite = ms[5] - ms[4];
  }
  traceGpuPasses(*impl_, frameSlot, ms);
  impl_->last = times;
  return times;
}

}  // namespace engine::render
