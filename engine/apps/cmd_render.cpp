// `arap render (SCENARIO.json | MESH)`: a headless picture of a deformed scenario (fixed and
// handle vertices coloured) or of a mesh as it is, written as PNG.
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <vector>

#include <sys/resource.h>
#include <nlohmann/json.hpp>

#include "arap/mesh_io.hpp"
#include "arap/trace.hpp"
#include "commands.hpp"
#include "deform_job.hpp"
#include "engine/gpu/context.hpp"
#include "engine/render/offscreen.hpp"
#include "engine/render/render_mesh.hpp"
#include "engine/render/renderer.hpp"

namespace app {

namespace {

struct RenderArgs {
  std::string input;
  std::string output;
  std::uint32_t width = 1280;
  std::uint32_t height = 800;
  int iterations = -1;
  std::string meshRoot;
  std::string backend = "auto";
  std::string device;
  bool showRest = false;
  bool noSsao = false;
  bool interactive = false;
  int timings = 0;
  std::string trace;
};

constexpr std::uint32_t kMaxSide = 8192;

/// Per-vertex flags from the constraints; a vertex in a handle shows as a handle.
std::vector<engine::render::VertexFlag> constraintFlags(const arap::Constraints& c,
                                                        std::size_t vertexCount) {
  using engine::render::VertexFlag;
  std::vector<VertexFlag> flags(vertexCount, VertexFlag::Free);
  for (auto v : c.fixed)
    if (v < vertexCount) flags[v] = VertexFlag::Fixed;
  for (const auto& h : c.handles)
    for (auto v : h.vertices)
      if (v < vertexCount) flags[v] = VertexFlag::Handle;
  return flags;
}

/// CPU time of the whole process (lavapipe's rasteriser threads included), milliseconds.
double processCpuMs() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const auto ms = [](const timeval& t) { return t.tv_sec * 1e3 + t.tv_usec * 1e-3; };
  return ms(usage.ru_utime) + ms(usage.ru_stime);
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

/// Renders `frames` more frames and prints their GPU pass times and wall-clock times as JSON.
/// Each publishes `pose` again first, as a frame of a drag does, so that each makes normals.
void printTimings(engine::render::Renderer& renderer, engine::render::RenderMesh& mesh,
                  const arap::Positions& pose, const engine::render::FrameSettings& settings,
                  engine::render::OffscreenTarget& target, int frames,
                  const std::filesystem::path& input) {
  using Clock = std::chrono::steady_clock;
  std::vector<double> wall, normals, scene, ssao, blur, composite, total;
  const double cpuStart = processCpuMs();
  for (int i = 0; i < frames; ++i) {
    arap::trace::Scope scope("frame", "render");
    mesh.setPositions(pose);
    const auto start = Clock::now();
    renderer.context().submitAndWait([&](const vk::raii::CommandBuffer& cmd) {
      renderer.record(cmd, mesh, settings, target.output());
    });
    wall.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
    const auto t = renderer.collectTimings();
    normals.push_back(t.normals);
    scene.push_back(t.scene);
    ssao.push_back(t.ssao);
    blur.push_back(t.blur);
    composite.push_back(t.composite);
    total.push_back(t.total());
  }
  const double cpuPerFrame = (processCpuMs() - cpuStart) / frames;
  const nlohmann::json doc = {
      {"input", input.string()},
      {"device", renderer.context().deviceName()},
      {"vertices", mesh.vertexCount()},
      {"triangles", mesh.triangleCount()},
      {"width", settings.camera.width},
      {"height", settings.camera.height},
      {"samples", settings.interactive ? 1 : int(renderer.options().samples)},
      {"ssao", settings.ssao && !settings.interactive},
      {"interactive", settings.interactive},
      {"frames", frames},
      {"gpu_ms_median",
       {{"normals", median(normals)},
        {"scene", median(scene)},
        {"ssao", median(ssao)},
        {"blur", median(blur)},
        {"composite", median(composite)},
        {"total", median(total)}}},
      {"wall_ms_median", median(wall)},
      {"wall_ms_min", *std::min_element(wall.begin(), wall.end())},
      // Load-independent: on a quiet machine the wall time is about this over the cores used.
      {"cpu_ms_per_frame", cpuPerFrame}};
  std::cout << doc.dump(2) << '\n';
}

int runRender(const RenderArgs& args) {
  namespace r = engine::render;
  if (args.width == 0 || args.height == 0 || args.width > kMaxSide || args.height > kMaxSide)
    return badInput("--width and --height must be between 1 and " + std::to_string(kMaxSide));
  auto backend = parseBackend(args.backend);
  if (!backend) return badInput(backend.error().message);
  const std::filesystem::path input = args.input;
  const std::filesystem::path output = args.output.empty()
                                           ? std::filesystem::path(input.stem().string() + ".png")
                                           : std::filesystem::path(args.output);
  if (arap::lowerExtension(output) != ".png")
    return badInput("-o " + output.string() + ": must end in .png");

  arap::Mesh rest;
  arap::Positions pose;
  std::vector<r::VertexFlag> flags;
  if (arap::lowerExtension(input) == ".json") {
    arap::trace::Scope scope("load and deform", "load");
    DeformOptions options;
    options.scenarioPath = input;
    options.meshRoot = args.meshRoot;
    options.iterations = args.iterations;
    options.backend = *backend;
    options.deviceName = args.device;
    auto result = deformScenario(options);
    if (!result) return badInput(result.error().message);
    for (const auto& note : result->notes) std::fprintf(stderr, "%s\n", note.c_str());
    rest = result->model->rest;
    pose = std::move(result->deformed);
    flags = constraintFlags(result->scenario.constraints, rest.vertexCount());
  } else {
    arap::trace::Scope scope("load", "load");
    auto mesh = arap::readMesh(input);
    if (!mesh) return badInput(mesh.error().message);
    rest = std::move(*mesh);
    pose = rest.positions;
    flags.assign(rest.vertexCount(), r::VertexFlag::Free);
  }

  std::optional<arap::trace::Scope> setup(std::in_place, "device and pipelines", "setup");
  engine::gpu::ContextOptions contextOptions;
  contextOptions.deviceName = args.device;
  auto context = engine::gpu::Context::create(contextOptions);
  if (!context) return badInput("no Vulkan device to render with: " + context.error().message);
  r::Renderer renderer(**context);
  r::RenderMesh mesh(renderer, rest);
  mesh.setPositions(pose);
  mesh.setFlags(flags);
  setup.reset();

  // Frame the rest pose and the deformed one together so that neither is cut off.
  r::Bounds bounds = r::boundsOf(rest.positions);
  bounds.extend(r::boundsOf(pose));
  r::FrameSettings settings;
  settings.camera = r::homeView(bounds, args.width, args.height);
  settings.showRest = args.showRest;
  settings.ssao = !args.noSsao;
  settings.interactive = args.interactive;
  r::OffscreenTarget target(renderer, args.width, args.height);
  std::optional<arap::trace::Scope> frame(std::in_place, "frame", "render");
  const r::RgbaImage image = r::renderToImage(renderer, mesh, settings, target);
  frame.reset();
  {
    arap::trace::Scope scope("write PNG", "io");
    if (auto written = r::writePng(output, image); !written)
      return badInput(written.error().message);
  }
  if (args.timings > 0) printTimings(renderer, mesh, pose, settings, target, args.timings, input);
  std::fprintf(stderr, "wrote %s (%u×%u, %u triangles, %s)\n", output.string().c_str(), args.width,
               args.height, mesh.triangleCount(), (*context)->deviceName().c_str());
  return 0;
}

}  // namespace

void registerRender(CLI::App& app, CommandRunner& runner) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* cmd = app.add_subcommand(
      "render", "Render a deformed scenario (.json) or a mesh to a PNG, without a window");
  cmd->add_option("input", args->input, "scenario (.json) or mesh (.obj, .ply, .off, .stl)")
      ->required();
  cmd->add_option("-o,--output", args->output, "PNG to write (default: the input's stem + .png)");
  cmd->add_option("--width", args->width, "image width in pixels (default 1280)");
  cmd->add_option("--height", args->height, "image height in pixels (default 800)");
  cmd->add_option("--iterations", args->iterations,
                  "local/global iterations (default: the scenario's)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--mesh-root", args->meshRoot, "folder the scenario's mesh path is relative to");
  cmd->add_option("--backend", args->backend, kBackendHelp);
  cmd->add_option("--device", args->device, "Vulkan device name (substring)");
  cmd->add_flag("--show-rest", args->showRest, "overlay the rest pose as a faint wireframe");
  cmd->add_flag("--no-ssao", args->noSsao, "no ambient occlusion");
  cmd->add_flag("--interactive", args->interactive,
                "the editor's frame while something moves: one sample, no ambient occlusion");
  cmd->add_option("--timings", args->timings,
                  "render N more frames and print their GPU pass and wall-clock times (JSON)")
      ->check(CLI::NonNegativeNumber);
  addTraceOption(cmd, args->trace);
  cmd->callback([args, &runner] {
    runner.run = [args] {
      return runTraced(args->trace, "render", [&] { return runRender(*args); });
    };
  });
}

}  // namespace app
