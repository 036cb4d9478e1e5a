#pragma once
// Internals shared by renderer.cpp, renderer_setup.cpp and render_mesh.cpp; not for callers.
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include <vulkan/vulkan_raii.hpp>

#include "engine/gpu/buffer.hpp"
#include "engine/gpu/context.hpp"
#include "engine/gpu/device_mesh.hpp"
#include "engine/gpu/timestamps.hpp"
#include "engine/render/image.hpp"
#include "engine/render/render_mesh.hpp"
#include "engine/render/renderer.hpp"

namespace engine::render {

// Timestamp slots of one frame: before the normals, then after each group of passes.
inline constexpr std::uint32_t kTimestampCount = 6;

inline constexpr vk::Format kSceneColorFormat = vk::Format::eR8G8B8A8Srgb;
inline constexpr vk::Format kDepthFormat = vk::Format::eD32Sfloat;
inline constexpr vk::Format kAoFormat = vk::Format::eR16G16Sfloat;

/// The background of interactive frames for one output extent, drawn once by the background
/// pipeline into an image of the output's format, then copied into each interactive frame's
/// output: on lavapipe shading it cost ~7 ms a frame at 1280 × 800, the copy well under 1.
struct BackgroundCache {
  BackgroundCache(const Renderer::Impl& renderer, vk::Extent2D extent);

  Image image;          // the output's format, transfer source once drawn
  OutputTarget target;  // a framebuffer over image (and a depth image backgroundPass ignores)
  bool drawn = false;
};

/// Attachments and descriptor sets that depend on the output's size.
struct FrameTargets {
  FrameTargets(const Renderer::Impl& renderer, vk::Extent2D extent);

  vk::Extent2D extent;
  vk::Extent2D aoExtent;  // half resolution, rounded up
  Image colorMs;          // multisampled scene colour, resolved into colorResolved
  Image depthMs;          // multisampled depth; the SSAO pass reads its sample 0
  Image colorResolved;    // the composite's input
  Image aoA;              // SSAO output, then the vertical blur's
  Image aoB;              // horizontal blur's
  bool fresh = true;      // AO images still in the undefined layout
  vk::raii::Framebuffer sceneFramebuffer = nullptr;
  vk::raii::Framebuffer ssaoFramebuffer = nullptr;   // into aoA
  vk::raii::Framebuffer blurHFramebuffer = nullptr;  // into aoB
  vk::raii::Framebuffer blurVFramebuffer = nullptr;  // into aoA
  // The sets are freed before their pool.
  vk::raii::DescriptorPool pool = nullptr;
  vk::raii::DescriptorSet ssaoSet = nullptr;
  vk::raii::DescriptorSet blurHSet = nullptr;
  vk::raii::DescriptorSet blurVSet = nullptr;
  vk::raii::DescriptorSet compositeSet = nullptr;
  std::optional<BackgroundCache> background;  // made by the first interactive frame to copy it
};

struct Renderer::Impl {
  Impl(const gpu::Context& context, const RendererOptions& options);  // renderer_setup.cpp

  const gpu::Context& context;
  RendererOptions options;
  bool encodeSrgb = false;  // the output format is UNORM: the composite shader encodes

  vk::raii::Sampler sampler = nullptr;        // nearest, clamped: for texelFetch
  vk::raii::Sampler linearSampler = nullptr;  // the composite's AO upsampling
  vk::raii::DescriptorSetLayout postSetLayout = nullptr;
  vk::raii::PipelineLayout meshLayout = nullptr;
  vk::raii::PipelineLayout postLayout = nullptr;
  /// The pipelines that draw the mesh and its wireframes, made for one render pass.
  struct MeshPipelines {
    vk::raii::Pipeline mesh = nullptr;        // two-sided, for open surfaces
    vk::raii::Pipeline closedMesh = nullptr;  // back faces culled
    vk::raii::Pipeline inwardMesh = nullptr;  // front faces culled (inward orientation)
    vk::raii::Pipeline wireHidden = nullptr;  // no depth test: the faint part
    vk::raii::Pipeline wire = nullptr;        // depth-tested: the visible part
  };

  // A full frame draws the mesh in the scene pass (options.samples, resolved; depth kept for
  // the SSAO pass) and composites it in the final pass. An interactive frame draws background,
  // mesh and overlay in the final pass alone, with one sample, straight into the output: the
  // full-screen composite was as dear as the mesh itself on a CPU rasteriser.
  vk::raii::RenderPass scenePass = nullptr;
  MeshPipelines scene;
  vk::raii::RenderPass aoPass = nullptr;
  /// Colour (the output) and depth (the output target's, cleared, not kept).
  vk::raii::RenderPass finalPass = nullptr;
  /// finalPass over an output that already holds the cached background: colour loaded from the
  /// transfer-destination layout it was copied in.
  vk::raii::RenderPass overPass = nullptr;
  /// finalPass into the cached background, left for the copies (transfer-source layout).
  vk::raii::RenderPass backgroundPass = nullptr;
  MeshPipelines direct;                     // in finalPass
  vk::raii::Pipeline background = nullptr;  // in finalPass: an interactive frame's background
  /// The normals pass reads its inputs from storage buffers (normals.comp, any mesh) or from
  /// uniform texel buffers (normals_texel.comp, faster on lavapipe) where the mesh's arrays fit
  /// the device's texel views; RenderMesh picks.
  struct NormalsPass {
    vk::raii::DescriptorSetLayout setLayout = nullptr;
    vk::raii::PipelineLayout layout = nullptr;
    vk::raii::Pipeline pipeline = nullptr;
  };
  NormalsPass storageNormals;
  NormalsPass texelNormals;
  vk::raii::Pipeline ssaoPipeline = nullptr;
  vk::raii::Pipeline blurPipeline = nullptr;
  /// Composite pipelines, specialised (render_shared.h) so that no pixel pays for a switch.
  enum Composite { Plain, WithAo, AoOnly, Count };
  std::array<vk::raii::Pipeline, Composite::Count> composite{nullptr, nullptr, nullptr};

  std::vector<gpu::TimestampQueries> timers;  // one per frame slot
  // Traces, per frame slot: when its frame was recorded (trace clock, µs; < 0: not traced) and
  // whether it ran the SSAO passes; then where the last traced GPU frame ended, so that frames
  // on the GPU track never overlap.
  struct TracedFrame {
    double recordedUs = -1;
    bool ssao = false;
  };
  std::vector<TracedFrame> traced;
  double gpuEndUs = 0;
  std::unique_ptr<FrameTargets> targets;
  PassTimes last;
};

struct RenderMesh::Impl {
  // render_mesh.cpp.
  Impl(const Renderer& renderer, const arap::Mesh& rest);

  /// The normals shader's descriptor set reading `positions` (made once per buffer).
  vk::DescriptorSet normalsSet(vk::Buffer positions);
  const Renderer::Impl::NormalsPass& normalsPass() const {
    return texelNormals ? renderer.texelNormals : renderer.storageNormals;
  }

  const gpu::Context& context;
  const Renderer::Impl& renderer;
  std::uint32_t vertexCount = 0;
  std::uint32_t triangleCount = 0;
  std::uint32_t edgeCount = 0;
  // Every edge has two faces: the faces turned away can be culled. Which side that is depends
  // on the orientation: inward when the enclosed volume comes out negative.
  bool closed = false;
  bool inward = false;
  Bounds restBounds;

  std::unique_ptr<gpu::DeviceMesh> ownedMesh;  // held by pointer: declared in engine/gpu
  gpu::DeviceMesh& mesh;                       // positions, triangles, face lists and normals
  const gpu::Buffer& triangles;  // mesh's #F × 3 uint32: index buffer and normals input
  const gpu::Buffer& normals;    // mesh's #V × 3 float, written by the normals shader
  gpu::UploadRing flags;         // #V uint32, a ring like the positions'
  gpu::Buffer restPositions;     // #V × 3 float
  gpu::Buffer edges;             // #E × 2 uint32, both wireframes' index buffer
  // The normals buffer holds the normals of this publish of the mesh's positions (0: none).
  std::uint64_t normalsOfVersion = 0;

  // The normals pass reads texel views of the mesh's arrays (Renderer::Impl::NormalsPass).
  bool texelNormals = false;
  vk::raii::BufferView trianglesView = nullptr;
  vk::raii::BufferView faceOffsetsView = nullptr;
  vk::raii::BufferView faceIdsView = nullptr;

  // The sets are freed before their pool; a source's view outlives its set.
  vk::raii::DescriptorPool pool = nullptr;
  struct PositionsSource {
    vk::Buffer buffer;
    vk::raii::BufferView view = nullptr;  // texel path only
    vk::raii::DescriptorSet set = nullptr;
  };
  std::vector<PositionsSource> sets;
};

}  // namespace engine::render
