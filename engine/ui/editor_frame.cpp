// The editor's frame loop: input (live or replayed), solver, panels, render and present.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <optional>

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_vulkan.h>
#include <imgui.h>

#include "arap/mesh_io.hpp"
#include "arap/trace.hpp"
#include "engine/ui/camera_control.hpp"
#include "engine/ui/editor_app.hpp"

namespace engine::ui {

namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

}  // namespace

arap::Result<void> EditorApp::run() {
  auto last = Clock::now();
  startRecovery();
  // A replay knows how many frames it runs: its profile does not reallocate on the way (up to
  // a bound, whatever frame numbers a script holds).
  if (script_ && !script_->events.empty())
    profile_.frames.reserve(
        std::min<std::size_t>(std::size_t(script_->events.back().frame) + 1, std::size_t{100000}));
  while (!quit_) {
    if (glfwWindowShouldClose(window_.get())) {
      if (script_ || quitConfirmed_ || !session_.undoStack().dirty()) break;
      glfwSetWindowShouldClose(window_.get(), GLFW_FALSE);
      quitDialog_ = true;
    }
    const bool rendered = frame();
    const auto now = Clock::now();
    if (rendered && !profile_.frames.empty())
      profile_.frames.back().wallMs = std::chrono::duration<double, std::milli>(now - last).count();
    last = now;
    if (script_ && nextEvent_ >= script_->events.size()) quit_ = true;
  }
  presenter_->context().device().waitIdle();
  // A clean exit: nothing left to recover.
  if (recovery_) recovery_->finish();
  if (!options_.record.empty()) {
    InputEvent end;
    end.type = EventType::Quit;
    end.frame = frame_;
    recorded_.events.push_back(end);
  }
  if (!options_.record.empty())
    if (auto w = arap::writeFileAtomically(options_.record, toJson(recorded_)); !w) return w;
  if (!options_.profile.empty())
    if (auto w = profile_.write(options_.profile); !w) return w;
  if (!scriptError_.empty()) return arap::makeError(scriptError_);
  if (options_.validation && presenter_->context().validationMessages() > 0)
    return arap::makeError(std::to_string(presenter_->context().validationMessages()) +
                           " Vulkan validation messages (printed above)");
  return {};
}

void EditorApp::dispatch(const InputEvent& event) {
  InputEvent e = event;
  dispatching_ = true;
  switch (e.type) {
    case EventType::MouseMove:
      if (!e.widget.empty()) {
        // Onto a widget where the panels drew it last frame.
        const auto at = widgets_.centre(e.widget);
        if (!at) {
          scriptError_ = "replay: frame " + std::to_string(e.frame) + ": no widget \"" + e.widget +
                         "\" on screen";
          quit_ = true;
          break;
        }
        e.x += at->x;
        e.y += at->y;
        e.widget.clear();  // recorded as the position it became
      }
      onEvent(e);
      break;
    case EventType::Key:
    case EventType::MouseButton:
    case EventType::Scroll:
    case EventType::Text:
    case EventType::Drop:
      onEvent(e);
      break;
    case EventType::Screenshot:
      screenshotPath_ = e.path;
      break;
    case EventType::SaveMesh:
      if (auto r = session_.saveMesh(e.path); !r)
        std::fprintf(stderr, "%s\n", r.error().message.c_str());
      break;
    case EventType::SaveScenario:
      if (auto r = session_.saveScenario(e.path); !r)
        std::fprintf(stderr, "%s\n", r.error().message.c_str());
      break;
    case EventType::Converge:
      session_.solver().poll(true);
      lastStep_ = session_.solver().converge(
          e.tolerance > 0 ? e.tolerance : session_.solver().tolerance(), e.iterations);
      poseDirty_ = true;
      break;
    case EventType::Quit:
      quit_ = true;
      break;
  }
  dispatching_ = false;
}

void EditorApp::updateFlags() {
  using render::VertexFlag;
  const std::size_t n = session_.model().rest.vertexCount();
  const EditState& state = session_.state();
  std::vector<VertexFlag> flags(n, VertexFlag::Free);
  if (state.region.size() == n)
    for (std::size_t v = 0; v < n; ++v)
      flags[v] = state.region[v] ? VertexFlag::Region : VertexFlag::Fixed;
  for (const auto& h : state.handles)
    for (auto v : h.vertices) flags[v] = VertexFlag::Handle;
  renderMesh_->setFlags(flags);
  if (sliceMesh_) sliceMesh_->setFlags(flags);
  flags_ = std::move(flags);
  flagsDirty_ = false;
}

bool EditorApp::frame() {
  arap::trace::Scope frameScope("frame", "frame");
  // Two frames in flight: this waits for the one recorded two frames ago, whose positions and
  // flags buffers the host may write below (the others stay with the frame still in flight).
  const std::uint32_t slot = presenter_->frameSlot();
  const std::optional<render::PassTimes> times = presenter_->waitForFrame();
  freeRetiredMeshes();
  FrameSample sample;
  sample.frame = frame_;
  const std::size_t timed = slotSample_[slot];  // the sample of the frame those times are of
  if (times && timed < profile_.frames.size()) {
    auto& prev = profile_.frames[timed];
    prev.normalsMs = times->normals;
    prev.sceneMs = times->scene;
    prev.ssaoMs = times->ssao;
    prev.blurMs = times->blur;
    prev.compositeMs = times->composite;
  }

  {
    arap::trace::Scope scope("events", "frame");
    glfwPollEvents();
    if (script_)
      while (nextEvent_ < script_->events.size() && script_->events[nextEvent_].frame <= frame_)
        dispatch(script_->events[nextEvent_++]);
  }
  {
    arap::trace::Scope scope("poll solver", "frame");
    // Deterministic replay: a pending factorisation is installed before this frame solves.
    session_.solver().poll(script_.has_value());
  }
  if (quit_) return false;

  // Replay advances held keys by a fixed 1/60 s a frame so that its camera is reproducible.
  const auto now = Clock::now();
  const double seconds = std::chrono::duration<double>(now - lastFrameStart_).count();
  lastFrameStart_ = now;
  const double frameSeconds = script_ ? 1.0 / 60.0 : std::min(seconds, 0.1);
  tools_.update(frameSeconds);
  const bool handleDrag = tools_.dragging() && tools_.mode() != ToolMode::Idle;
  if (handleDrag && !wasDragging_) dragStartEnergy_ = lastStep_.energy;
  wasDragging_ = handleDrag;

  std::optional<arap::trace::Scope> solveScope(std::in_place, "solve", "solve");
  // The solve runs on the session's thread: a frame only takes in its latest pose.
  session_.solver().setTolerance(tolerance_);
  const StepStats step = session_.solver().update();
  solveScope.reset();
  if (!step.notice.empty()) {  // the GPU step failed and the CPU one took over, once
    std::fprintf(stderr, "edit: %s\n", step.notice.c_str());
    setStatus(step.notice, true);
  }
  if (step.iterations > 0) {
    lastStep_ = step;
    poseDirty_ = true;
  }
  if (step.convergeEnded)  // the toolbox's Converge, run while these frames kept coming
    setStatus(session_.solver().converged()
                  ? "converged after " + std::to_string(step.iterations) + " iterations"
                  : "converge stopped: " + session_.solver().status());
  sample.localMs = step.localMs;
  sample.solveMs = step.solveMs;
  sample.iterations = step.iterations;
  sample.energy = step.energy;
  if (step.iterations > 0) {
    energyHistory_.push_back(float(step.energy));
    if (energyHistory_.size() > 240) energyHistory_.erase(energyHistory_.begin());
  }

  std::optional<arap::trace::Scope> uploadScope(std::in_place, "upload", "frame");
  const auto upload = Clock::now();
  if (flagsDirty_) updateFlags();
  if (poseDirty_) {
    // Published from the CPU pose on this thread whichever step runs: the GPU step never
    // writes the positions drawn.
    renderMesh_->setPositions(session_.pose());
    if (slice_.on() || sliceMesh_) updateSlice();
    poseDirty_ = sliceDirty_ = false;
    poseChanged();
  } else if (sliceDirty_) {
    updateSlice();
    sliceDirty_ = false;
    updateVertexNormals();
    hoverPoseVersion_ = -1;  // what lies under the cursor changed
  }
  sample.uploadMs = msSince(upload);
  uploadScope.reset();

  std::optional<arap::trace::Scope> panelScope(std::in_place, "panels", "frame");
  // The planes follow the pose's bounding sphere and the eye, wherever zoom and orbit put it.
  fitDepthRange(camera_, poseBounds_);
  updateHover();
  ImGuiIO& io = ImGui::GetIO();
  io.DisplaySize = {float(camera_.width), float(camera_.height)};
  io.DeltaTime = float(std::max(frameSeconds, 1e-4));
  imguiInput_.apply(io);
  widgets_.clear();
  ImGui_ImplVulkan_NewFrame();
  ImGui::NewFrame();
  if (panels_.visible) drawPanels();
  drawStatusLine();
  if (panels_.help) drawHelp();
  drawBrowser();
  if (recovery_ && recovery_->offer()) drawRecoveryDialog();
  if (quitDialog_) drawQuitDialog();
  drawOverlay();
  ImGui::Render();
  sample.overlayVertices = ImGui::GetDrawData()->TotalVtxCount;
  notePanels();
  panelScope.reset();

  settings_.camera = camera_;
  settings_.ssao = panels_.ssao;
  // While something moves, interactive frames (one sample, no SSAO); full ones at rest.
  const bool atRest = restTracker_.atRest(settings_.camera, session_.pose(), tools_.dragging());
  settings_.interactive = panels_.lightWhileDragging && !atRest;
  const auto overlay = [](const vk::raii::CommandBuffer& c) {
    ImGui_ImplVulkan_RenderDrawData(ImGui::GetDrawData(), *c);
  };
  reportScreenshot(presenter_->present(drawnMesh(), settings_, overlay, screenshotPath_));
  screenshotPath_.clear();
  if (presenter_->extent().width != camera_.width ||
      presenter_->extent().height != camera_.height) {
    camera_.width = presenter_->extent().width;
    camera_.height = presenter_->extent().height;
    profile_.width = camera_.width;
    profile_.height = camera_.height;
  }
  if (auto w = autosave(); !w) std::fprintf(stderr, "autosave: %s\n", w.error().message.c_str());
  sample.rssMiB = double(residentBytes()) / double(1 << 20);
  slotSample_[slot] = profile_.frames.size();
  profile_.frames.push_back(sample);
  if (!frameHistory_.empty() || profile_.frames.size() > 1) {
    frameHistory_.push_back(float(
        profile_.frames.size() > 1 ? profile_.frames[profile_.frames.size() - 2].wallMs : 0.0));
    if (frameHistory_.size() > 240) frameHistory_.erase(frameHistory_.begin());
  }
  ++frame_;
  return true;
}

void EditorApp::startRecovery() {
  lastAutosave_ = Clock::now();
  autosaved_ = autosaveContent(session_);
  // A replay autosaves, and is offered what a crash left, only when it names the file: its
  // runs stay alike and never see a person's autosaves.
  if (script_ && options_.autosave.empty()) {
    autosavePath_ = "off (a replay autosaves only with --autosave)";
    return;
  }
  recovery_ = Recovery::start(options_.autosave);
  autosavePath_ = recovery_->path().empty() ? std::filesystem::path("off") : recovery_->path();
  if (!recovery_->problem().empty()) setStatus(recovery_->problem(), true);
}

arap::Result<void> EditorApp::autosave(bool force) {
  if (!recovery_ || !recovery_->canWrite()) return {};
  const auto now = Clock::now();
  if (!force && now - lastAutosave_ < std::chrono::seconds(5)) return {};
  lastAutosave_ = now;
  AutosaveContent content = autosaveContent(session_);
  if (content == autosaved_) return {};
  if (auto w = session_.saveScenario(recovery_->path(), false); !w) return w;
  autosaved_ = std::move(content);
  return {};
}

}  // namespace engine::ui
