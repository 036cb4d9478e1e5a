// Renderer::Impl: samplers, descriptor layouts, render passes and pipelines (all fixed for the
// renderer's life).
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "engine/render/render_internal.hpp"
#include "render_shared.h"

namespace engine::render {

namespace {

const std::uint32_t kNormalsComp[] = {
#include "shaders/normals.comp.inc"
};
const std::uint32_t kNormalsTexelComp[] = {
#include "shaders/normals_texel.comp.inc"
};
const std::uint32_t kMeshVert[] = {
#include "shaders/mesh.vert.inc"
};
const std::uint32_t kMeshFrag[] = {
#include "shaders/mesh.frag.inc"
};
const std::uint32_t kWireVert[] = {
#include "shaders/wire.vert.inc"
};
const std::uint32_t kWireFrag[] = {
#include "shaders/wire.frag.inc"
};
const std::uint32_t kFullscreenVert[] = {
#include "shaders/fullscreen.vert.inc"
};
const std::uint32_t kSsaoFrag[] = {
#include "shaders/ssao.frag.inc"
};
const std::uint32_t kBlurFrag[] = {
#include "shaders/blur.frag.inc"
};
const std::uint32_t kCompositeFrag[] = {
#include "shaders/composite.frag.inc"
};
const std::uint32_t kBackgroundFrag[] = {
#include "shaders/background.frag.inc"
};

vk::raii::ShaderModule makeModule(const vk::raii::Device& device,
                                  std::span<const std::uint32_t> code) {
  return {device, vk::ShaderModuleCreateInfo({}, code.size_bytes(), code.data())};
}

bool isSrgb(vk::Format format) {
  switch (format) {
    case vk::Format::eR8G8B8A8Srgb:
    case vk::Format::eB8G8R8A8Srgb:
    case vk::Format::eA8B8G8R8SrgbPack32:
    case vk::Format::eR8G8B8Srgb:
    case vk::Format::eB8G8R8Srgb:
      return true;
    default:
      return false;
  }
}

vk::raii::DescriptorSetLayout makeSetLayout(const vk::raii::Device& device, vk::DescriptorType type,
                                            std::uint32_t count, vk::ShaderStageFlags stages) {
  std::vector<vk::DescriptorSetLayoutBinding> bindings;
  for (std::uint32_t i = 0; i < count; ++i) bindings.emplace_back(i, type, 1, stages);
  return {device, vk::DescriptorSetLayoutCreateInfo({}, bindings)};
}

vk::raii::PipelineLayout makePipelineLayout(const vk::raii::Device& device,
                                            const vk::raii::DescriptorSetLayout* setLayout,
                                            vk::ShaderStageFlags pushStages,
                                            std::uint32_t pushBytes) {
  const vk::PushConstantRange range(pushStages, 0, pushBytes);
  vk::PipelineLayoutCreateInfo info;
  vk::DescriptorSetLayout set;
  if (setLayout) {
    set = **setLayout;
    info.setSetLayouts(set);
  }
  info.setPushConstantRanges(range);
  return {device, info};
}

// The normals pass: bindings 0-3 the inputs (of `inputs` type), 4 the output (storage).
Renderer::Impl::NormalsPass makeNormalsPass(const vk::raii::Device& device,
                                            std::span<const std::uint32_t> code,
                                            vk::DescriptorType inputs) {
  using Stage = vk::ShaderStageFlagBits;
  std::vector<vk::DescriptorSetLayoutBinding> bindings;
  for (std::uint32_t i = 0; i < 4; ++i) bindings.emplace_back(i, inputs, 1, Stage::eCompute);
  bindings.emplace_back(shader::kNormalsOut, vk::DescriptorType::eStorageBuffer, 1,
                        Stage::eCompute);
  Renderer::Impl::NormalsPass pass;
  pass.setLayout = vk::raii::DescriptorSetLayout(device, {{}, bindings});
  pass.layout =
      makePipelineLayout(device, &pass.setLayout, Stage::eCompute, sizeof(shader::NormalsPush));
  const auto module = makeModule(device, code);
  const vk::ComputePipelineCreateInfo info(
      {}, vk::PipelineShaderStageCreateInfo({}, Stage::eCompute, *module, "main"), *pass.layout);
  pass.pipeline = vk::raii::Pipeline(device, nullptr, info);
  return pass;
}

// Scene pass (samples > 1): 0 multisampled colour, 1 multisampled depth (kept for the SSAO
// pass), 2 resolved colour.
vk::raii::RenderPass makeScenePass(const vk::raii::Device& device,
                                   vk::SampleCountFlagBits samples) {
  using L = vk::ImageLayout;
  using Load = vk::AttachmentLoadOp;
  using Store = vk::AttachmentStoreOp;
  const auto attachment = [](vk::Format format, vk::SampleCountFlagBits count, Load load,
                             Store store, L finalLayout) {
    return vk::AttachmentDescription({}, format, count, load, store, Load::eDontCare,
                                     Store::eDontCare, L::eUndefined, finalLayout);
  };
  const std::array attachments{
      attachment(kSceneColorFormat, samples, Load::eClear, Store::eDontCare,
                 L::eColorAttachmentOptimal),
      attachment(kDepthFormat, samples, Load::eClear, Store::eStore, L::eShaderReadOnlyOptimal),
      attachment(kSceneColorFormat, vk::SampleCountFlagBits::e1, Load::eDontCare, Store::eStore,
                 L::eShaderReadOnlyOptimal)};
  const vk::AttachmentReference colorRef(0, L::eColorAttachmentOptimal);
  const vk::AttachmentReference depthRef(1, L::eDepthStencilAttachmentOptimal);
  const vk::AttachmentReference resolveRef(2, L::eColorAttachmentOptimal);
  vk::SubpassDescription subpass({}, vk::PipelineBindPoint::eGraphics, {}, colorRef, resolveRef,
                                 &depthRef);
  using S = vk::PipelineStageFlagBits;
  using A = vk::AccessFlagBits;
  const vk::PipelineStageFlags writeStages =
      S::eColorAttachmentOutput | S::eEarlyFragmentTests | S::eLateFragmentTests;
  const vk::AccessFlags writes = A::eColorAttachmentWrite | A::eDepthStencilAttachmentWrite;
  const std::array dependencies{
      // The previous frame's post passes read these images; its attachment writes came before.
      vk::SubpassDependency(VK_SUBPASS_EXTERNAL, 0, S::eFragmentShader | writeStages, writeStages,
                            writes, writes | A::eDepthStencilAttachmentRead),
      vk::SubpassDependency(0, VK_SUBPASS_EXTERNAL, writeStages, S::eFragmentShader, writes,
                            A::eShaderRead),
  };
  return {device, vk::RenderPassCreateInfo({}, attachments, subpass, dependencies)};
}

// The final pass and its variants: 0 the output (`colorLoad` from `initialLayout`, left in
// `finalLayout`), 1 depth (cleared, not kept; only an interactive frame tests against it). The
// variants differ only in load operations and layouts, so they are compatible: the pipelines
// made for one (the caller's overlay too) draw in all of them.
vk::raii::RenderPass makeFinalPass(const vk::raii::Device& device, vk::Format format,
                                   vk::AttachmentLoadOp colorLoad, vk::ImageLayout initialLayout,
                                   vk::ImageLayout finalLayout) {
  using L = vk::ImageLayout;
  using S = vk::PipelineStageFlagBits;
  using A = vk::AccessFlagBits;
  using Load = vk::AttachmentLoadOp;
  using Store = vk::AttachmentStoreOp;
  const std::array attachments{
      vk::AttachmentDescription({}, format, vk::SampleCountFlagBits::e1, colorLoad, Store::eStore,
                                Load::eDontCare, Store::eDontCare, initialLayout, finalLayout),
      vk::AttachmentDescription({}, kDepthFormat, vk::SampleCountFlagBits::e1, Load::eClear,
                                Store::eDontCare, Load::eDontCare, Store::eDontCare, L::eUndefined,
                                L::eDepthStencilAttachmentOptimal)};
  const vk::AttachmentReference color(0, L::eColorAttachmentOptimal);
  const vk::AttachmentReference depth(1, L::eDepthStencilAttachmentOptimal);
  const vk::SubpassDescription subpass({}, vk::PipelineBindPoint::eGraphics, {}, color, {}, &depth);
  const vk::PipelineStageFlags tests = S::eEarlyFragmentTests | S::eLateFragmentTests;
  const std::array dependencies{
      // Inputs written by earlier passes; earlier reads of (or copies from, or the cached
      // background's copy into) the output; the last frame's depth tests on the same depth
      // image.
      vk::SubpassDependency(
          VK_SUBPASS_EXTERNAL, 0,
          S::eColorAttachmentOutput | S::eFragmentShader | S::eTransfer | tests,
          S::eColorAttachmentOutput | S::eFragmentShader | tests,
          A::eColorAttachmentWrite | A::eDepthStencilAttachmentWrite | A::eTransferWrite,
          A::eColorAttachmentRead | A::eColorAttachmentWrite | A::eShaderRead |
              A::eDepthStencilAttachmentRead | A::eDepthStencilAttachmentWrite),
      vk::SubpassDependency(0, VK_SUBPASS_EXTERNAL, S::eColorAttachmentOutput, S::eTransfer,
                            A::eColorAttachmentWrite, A::eTransferRead),
  };
  return {device, vk::RenderPassCreateInfo({}, attachments, subpass, dependencies)};
}

// The AO passes: one colour attachment, left for the next pass to read.
vk::raii::RenderPass makeAoPass(const vk::raii::Device& device) {
  using L = vk::ImageLayout;
  using S = vk::PipelineStageFlagBits;
  using A = vk::AccessFlagBits;
  const vk::AttachmentDescription attachment(
      {}, kAoFormat, vk::SampleCountFlagBits::e1, vk::AttachmentLoadOp::eDontCare,
      vk::AttachmentStoreOp::eStore, vk::AttachmentLoadOp::eDontCare,
      vk::AttachmentStoreOp::eDontCare, L::eUndefined, L::eShaderReadOnlyOptimal);
  const vk::AttachmentReference color(0, L::eColorAttachmentOptimal);
  const vk::SubpassDescription subpass({}, vk::PipelineBindPoint::eGraphics, {}, color);
  const std::array dependencies{
      // Inputs written by earlier passes; earlier reads of the attachment.
      vk::SubpassDependency(VK_SUBPASS_EXTERNAL, 0, S::eColorAttachmentOutput | S::eFragmentShader,
                            S::eColorAttachmentOutput | S::eFragmentShader,
                            A::eColorAttachmentWrite, A::eColorAttachmentWrite | A::eShaderRead),
      vk::SubpassDependency(0, VK_SUBPASS_EXTERNAL, S::eColorAttachmentOutput, S::eFragmentShader,
                            A::eColorAttachmentWrite, A::eShaderRead),
  };
  return {device, vk::RenderPassCreateInfo({}, attachment, subpass, dependencies)};
}

struct GraphicsDesc {
  std::span<const std::uint32_t> vert;
  std::span<const std::uint32_t> frag;
  std::span<const vk::VertexInputBindingDescription> bindings;
  std::span<const vk::VertexInputAttributeDescription> attributes;
  vk::PrimitiveTopology topology = vk::PrimitiveTopology::eTriangleList;
  vk::SampleCountFlagBits samples = vk::SampleCountFlagBits::e1;
  bool depthTest = false;
  bool depthWrite = false;
  vk::CullModeFlags cull = vk::CullModeFlagBits::eNone;
  std::span<const vk::PipelineColorBlendAttachmentState> blends;
  const vk::SpecializationInfo* fragSpecialization = nullptr;
  vk::PipelineLayout layout;
  vk::RenderPass renderPass;
};

vk::raii::Pipeline makeGraphics(const vk::raii::Device& device, const GraphicsDesc& d) {
  const auto vert = makeModule(device, d.vert);
  const auto frag = makeModule(device, d.frag);
  const std::array stages{
      vk::PipelineShaderStageCreateInfo({}, vk::ShaderStageFlagBits::eVertex, *vert, "main"),
      vk::PipelineShaderStageCreateInfo({}, vk::ShaderStageFlagBits::eFragment, *frag, "main",
                                        d.fragSpecialization)};
  const vk::PipelineVertexInputStateCreateInfo vertexInput({}, d.bindings, d.attributes);
  const vk::PipelineInputAssemblyStateCreateInfo assembly({}, d.topology);
  const vk::PipelineViewportStateCreateInfo viewport({}, 1, nullptr, 1, nullptr);
  vk::PipelineRasterizationStateCreateInfo raster;
  raster.setPolygonMode(vk::PolygonMode::eFill)
      .setCullMode(d.cull)
      // Counter-clockwise seen from outside stays so on screen: the projection flips y and so
      // does the framebuffer.
      .setFrontFace(vk::FrontFace::eCounterClockwise)
      .setLineWidth(1.0f);
  const vk::PipelineMultisampleStateCreateInfo multisample({}, d.samples);
  vk::PipelineDepthStencilStateCreateInfo depth;
  depth.setDepthTestEnable(d.depthTest)
      .setDepthWriteEnable(d.depthWrite)
      .setDepthCompareOp(vk::CompareOp::eLessOrEqual);
  const vk::PipelineColorBlendStateCreateInfo blend({}, false, vk::LogicOp::eCopy, d.blends);
  const std::array dynamics{vk::DynamicState::eViewport, vk::DynamicState::eScissor};
  const vk::PipelineDynamicStateCreateInfo dynamic({}, dynamics);
  const vk::GraphicsPipelineCreateInfo info({}, stages, &vertexInput, &assembly, nullptr, &viewport,
                                            &raster, &multisample, &depth, &blend, &dynamic,
                                            d.layout, d.renderPass, 0);
  return {device, nullptr, info};
}

constexpr vk::ColorComponentFlags kRgba =
    vk::ColorComponentFlagBits::eR | vk::ColorComponentFlagBits::eG |
    vk::ColorComponentFlagBits::eB | vk::ColorComponentFlagBits::eA;

vk::PipelineColorBlendAttachmentState opaque() {
  return vk::PipelineColorBlendAttachmentState().setColorWriteMask(kRgba);
}

/// Bool specialization constant kSpecEncodeSrgb; `value` must outlive the pipeline's creation.
vk::SpecializationInfo encodeSrgbConstant(const vk::Bool32& value,
                                          vk::SpecializationMapEntry& entry) {
  entry = vk::SpecializationMapEntry(shader::kSpecEncodeSrgb, 0, sizeof(vk::Bool32));
  return vk::SpecializationInfo(1, &entry, sizeof(vk::Bool32), &value);
}

/// The mesh and wireframe pipelines for `pass` (with `samples`); `encodeSrgb`: the colour
/// attachment is UNORM and the shaders encode.
Renderer::Impl::MeshPipelines makeMeshPipelines(const vk::raii::Device& device,
                                                vk::SampleCountFlagBits samples,
                                                vk::PipelineLayout layout, vk::RenderPass pass,
                                                bool encodeSrgb) {
  Renderer::Impl::MeshPipelines s;
  const vk::Bool32 encode = encodeSrgb;
  vk::SpecializationMapEntry entry;
  const vk::SpecializationInfo specialization = encodeSrgbConstant(encode, entry);
  // Positions, normals (#V × 3 float each) and flags (#V uint32), each in its own buffer.
  const std::array meshBindings{vk::VertexInputBindingDescription(0, 3 * sizeof(float)),
                                vk::VertexInputBindingDescription(1, 3 * sizeof(float)),
                                vk::VertexInputBindingDescription(2, sizeof(std::uint32_t))};
  const std::array meshAttributes{
      vk::VertexInputAttributeDescription(0, 0, vk::Format::eR32G32B32Sfloat, 0),
      vk::VertexInputAttributeDescription(1, 1, vk::Format::eR32G32B32Sfloat, 0),
      vk::VertexInputAttributeDescription(2, 2, vk::Format::eR32Uint, 0)};
  const std::array meshBlends{opaque()};
  GraphicsDesc meshDesc{.vert = kMeshVert,
                        .frag = kMeshFrag,
                        .bindings = meshBindings,
                        .attributes = meshAttributes,
                        .samples = samples,
                        .depthTest = true,
                        .depthWrite = true,
                        .blends = meshBlends,
                        .fragSpecialization = &specialization,
                        .layout = layout,
                        .renderPass = pass};
  s.mesh = makeGraphics(device, meshDesc);
  // Culling halves the triangles a CPU rasteriser sets up, its main cost on closed meshes.
  meshDesc.cull = vk::CullModeFlagBits::eBack;
  s.closedMesh = makeGraphics(device, meshDesc);
  meshDesc.cull = vk::CullModeFlagBits::eFront;
  s.inwardMesh = makeGraphics(device, meshDesc);

  // The wireframe blends over the colour; premultiplied alpha keeps the coverage right. It
  // writes no depth, so the AO sees only the surface. Drawn twice: faint everywhere, then
  // stronger where it is not hidden by the surface.
  const std::array wireBindings{meshBindings[0]};
  const std::array wireAttributes{meshAttributes[0]};
  const std::array wireBlends{vk::PipelineColorBlendAttachmentState(
      true, vk::BlendFactor::eSrcAlpha, vk::BlendFactor::eOneMinusSrcAlpha, vk::BlendOp::eAdd,
      vk::BlendFactor::eOne, vk::BlendFactor::eOneMinusSrcAlpha, vk::BlendOp::eAdd, kRgba)};
  GraphicsDesc wire{.vert = kWireVert,
                    .frag = kWireFrag,
                    .bindings = wireBindings,
                    .attributes = wireAttributes,
                    .topology = vk::PrimitiveTopology::eLineList,
                    .samples = samples,
                    .depthTest = false,
                    .depthWrite = false,
                    .blends = wireBlends,
                    .fragSpecialization = &specialization,
                    .layout = layout,
                    .renderPass = pass};
  s.wireHidden = makeGraphics(device, wire);
  wire.depthTest = true;
  s.wire = makeGraphics(device, wire);
  return s;
}

}  // namespace

Renderer::Impl::Impl(const gpu::Context& ctx, const RendererOptions& opts)
    : context(ctx), options(opts), encodeSrgb(!isSrgb(opts.outputFormat)) {
  const auto& device = context.device();
  using Stage = vk::ShaderStageFlagBits;

  sampler = vk::raii::Sampler(device, vk::SamplerCreateInfo{}
                                          .setMagFilter(vk::Filter::eNearest)
                                          .setMinFilter(vk::Filter::eNearest)
                                          .setAddressModeU(vk::SamplerAddressMode::eClampToEdge)
                                          .setAddressModeV(vk::SamplerAddressMode::eClampToEdge)
                                          .setAddressModeW(vk::SamplerAddressMode::eClampToEdge)
                                          .setMaxLod(0.0f));
  linearSampler =
      vk::raii::Sampler(device, vk::SamplerCreateInfo{}
                                    .setMagFilter(vk::Filter::eLinear)
                                    .setMinFilter(vk::Filter::eLinear)
                                    .setAddressModeU(vk::SamplerAddressMode::eClampToEdge)
                                    .setAddressModeV(vk::SamplerAddressMode::eClampToEdge)
                                    .setAddressModeW(vk::SamplerAddressMode::eClampToEdge)
                                    .setMaxLod(0.0f));

  postSetLayout =
      makeSetLayout(device, vk::DescriptorType::eCombinedImageSampler, 3, Stage::eFragment);
  meshLayout = makePipelineLayout(device, nullptr, Stage::eVertex | Stage::eFragment,
                                  sizeof(shader::MeshPush));
  postLayout =
      makePipelineLayout(device, &postSetLayout, Stage::eFragment, sizeof(shader::PostPush));

  scenePass = makeScenePass(device, options.samples);
  scene = makeMeshPipelines(device, options.samples, *meshLayout, *scenePass, false);
  aoPass = makeAoPass(device);
  using Load = vk::AttachmentLoadOp;
  using L = vk::ImageLayout;
  finalPass = makeFinalPass(device, options.outputFormat, Load::eDontCare, L::eUndefined,
                            options.outputLayout);
  overPass = makeFinalPass(device, options.outputFormat, Load::eLoad, L::eTransferDstOptimal,
                           options.outputLayout);
  backgroundPass = makeFinalPass(device, options.outputFormat, Load::eDontCare, L::eUndefined,
                                 L::eTransferSrcOptimal);
  direct =
      makeMeshPipelines(device, vk::SampleCountFlagBits::e1, *meshLayout, *finalPass, encodeSrgb);

  storageNormals = makeNormalsPass(device, kNormalsComp, vk::DescriptorType::eStorageBuffer);
  texelNormals =
      makeNormalsPass(device, kNormalsTexelComp, vk::DescriptorType::eUniformTexelBuffer);

  const std::array postBlend{opaque()};
  GraphicsDesc post;
  post.vert = kFullscreenVert;
  post.blends = postBlend;
  post.layout = *postLayout;
  post.renderPass = *aoPass;
  post.frag = kSsaoFrag;
  ssaoPipeline = makeGraphics(device, post);
  post.frag = kBlurFrag;
  blurPipeline = makeGraphics(device, post);
  post.frag = kCompositeFrag;
  post.renderPass = *finalPass;
  for (int kind = 0; kind < Composite::Count; ++kind) {
    const std::array<vk::Bool32, 3> values{encodeSrgb, kind != Composite::Plain,
                                           kind == Composite::AoOnly};
    const std::array entries{
        vk::SpecializationMapEntry(shader::kSpecEncodeSrgb, 0, sizeof(vk::Bool32)),
        vk::SpecializationMapEntry(shader::kCompositeAo, sizeof(vk::Bool32), sizeof(vk::Bool32)),
        vk::SpecializationMapEntry(shader::kCompositeAoOnly, 2 * sizeof(vk::Bool32),
                                   sizeof(vk::Bool32))};
    const auto specialization = vk::SpecializationInfo()
                                    .setMapEntries(entries)
                                    .setDataSize(sizeof(values))
                                    .setPData(values.data());
    post.fragSpecialization = &specialization;
    composite[kind] = makeGraphics(device, post);
  }
  {
    const vk::Bool32 encode = encodeSrgb;
    vk::SpecializationMapEntry entry;
    const vk::SpecializationInfo specialization = encodeSrgbConstant(encode, entry);
    post.frag = kBackgroundFrag;
    post.fragSpecialization = &specialization;
    background = makeGraphics(device, post);
  }

  timers.reserve(options.framesInFlight);
  for (std::uint32_t i = 0; i < options.framesInFlight; ++i)
    timers.emplace_back(context, kTimestampCount);
  traced.assign(options.framesInFlight, {});
}

}  // namespace engine::render
