// What the editor draws over the 3D view with Dear ImGui's background list (under the panels,
// over the shaded mesh): the distortion colour map, handle vertices as points, the hovered
// vertex, the lasso, the handle box, the brush and the gizmo with its rings. And screenshots of
// the view: one frame drawn without the panels and the cursor's marks.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numeric>
#include <system_error>
#include <vector>

#include <imgui.h>

#include "engine/ui/distortion.hpp"
#include "engine/ui/editor_app.hpp"

namespace engine::ui {

namespace fs = std::filesystem;

namespace {

constexpr ImU32 kAxisColours[3] = {IM_COL32(230, 70, 70, 255), IM_COL32(80, 210, 80, 255),
                                   IM_COL32(80, 130, 250, 255)};

glm::dvec3 at(const arap::Positions& p, std::size_t v) {
  return {p(Eigen::Index(v), 0), p(Eigen::Index(v), 1), p(Eigen::Index(v), 2)};
}

ImVec2 px(const glm::dvec3& projected) {
  return {float(projected.x), float(projected.y)};
}

}  // namespace

void EditorApp::poseChanged() {
  ++poseVersion_;
  const arap::Positions& pose = session_.pose();
  poseBounds_ = render::boundsOf(pose);
  updateVertexNormals();
}

void EditorApp::updateVertexNormals() {
  const arap::Positions& pose = session_.pose();
  // Vertex normals (area-weighted) only while there are handle points to cull with them.
  vertexNormals_.clear();
  if (session_.state().handles.empty()) return;
  const arap::Triangles& t = surface();
  std::vector<glm::dvec3> normals(std::size_t(pose.rows()), glm::dvec3(0.0));
  for (Eigen::Index f = 0; f < t.rows(); ++f) {
    const glm::dvec3 a = at(pose, t(f, 0)), b = at(pose, t(f, 1)), c = at(pose, t(f, 2));
    const glm::dvec3 n = glm::cross(b - a, c - a);
    for (int k = 0; k < 3; ++k) normals[t(f, k)] += n;
  }
  vertexNormals_.resize(normals.size());
  for (std::size_t v = 0; v < normals.size(); ++v) vertexNormals_[v] = glm::vec3(normals[v]);
}

void EditorApp::updateHover() {
  const glm::dvec2 c = tools_.cursor();
  const render::Camera& cam = camera_;
  const bool same = c == hoverCursor_ && hoverPoseVersion_ == poseVersion_ &&
                    cam.eye == hoverCamera_.eye && cam.target == hoverCamera_.target &&
                    cam.up == hoverCamera_.up && cam.width == hoverCamera_.width &&
                    cam.height == hoverCamera_.height;
  if (same) return;
  hoverCursor_ = c;
  hoverPoseVersion_ = poseVersion_;
  hoverCamera_ = cam;
  // Nothing is hovered over a panel or while the camera or a handle is being dragged.
  if (wantsMouse(c.x, c.y) || tools_.dragging()) {
    hover_.reset();
    return;
  }
  hover_ = tools_.surfaceAt(c);
}

void EditorApp::drawOverlay() {
  ImDrawList* draw = ImGui::GetBackgroundDrawList();
  if (panels_.distortion) drawDistortion(draw);
  drawPoints(draw);
  if (screenshotFrame()) {
    // The picture is the view: the mesh, its colours and the handles' points.
    auto path = nextScreenshotPath();
    if (!path) {
      screenshotAt_ = -1;
      setStatus(path.error().message, true);
      return;
    }
    screenshotFile_ = path.value();
    screenshotPath_ = screenshotFile_.string();
    return;
  }
  if (tools_.brushOn()) drawBrush(draw);
  if (hover_ && !tools_.brushOn()) {
    const glm::dvec3 p = camera_.project(at(session_.pose(), hover_->vertex));
    draw->AddCircle(px(p), 7.0f, IM_COL32(255, 255, 255, 230), 16, 2.0f);
    draw->AddCircleFilled(px(p), 2.5f, IM_COL32(255, 255, 255, 230));
  }
  const ImU32 lassoColour = IM_COL32(80, 230, 120, 255);
  const auto& corners = tools_.lassoCorners();
  if (tools_.mode() == ToolMode::Lasso && !corners.empty()) {
    std::vector<ImVec2> points;
    for (const auto& corner : corners) points.push_back({float(corner.x), float(corner.y)});
    const glm::dvec2 cur = tools_.cursor();
    points.push_back({float(cur.x), float(cur.y)});
    draw->AddPolyline(points.data(), int(points.size()), lassoColour, ImDrawFlags_Closed, 2.0f);
  }
  drawGizmo(draw);
  if (tools_.mode() == ToolMode::HandleBox) {
    const glm::dvec2 a = tools_.pressPosition();
    const glm::dvec2 b = tools_.cursor();
    draw->AddRect({float(std::min(a.x, b.x)), float(std::min(a.y, b.y))},
                  {float(std::max(a.x, b.x)), float(std::max(a.y, b.y))},
                  IM_COL32(255, 160, 60, 255), 0.0f, 0, 2.0f);
  }
}

void EditorApp::drawPoints(ImDrawList* draw) {
  // Handle vertices as points, so that a one-vertex handle is visible; those facing away are
  // left out (their normal points away from the eye). The current group is brighter.
  // A large handle has thousands of points, and on a CPU rasteriser their triangles cost as
  // much as the mesh's: each is two plain quads (the dark one under the bright one reads as its
  // outline; with anti-aliased fringes and a stroked outline it took 18 triangles), and
  // only one point is drawn per 2 × 2 pixel cell, where more would cover the same pixels.
  const arap::Positions& pose = session_.pose();
  if (vertexNormals_.size() != std::size_t(pose.rows())) return;
  const ImDrawListFlags aa = draw->Flags;
  draw->Flags &= ~(ImDrawListFlags_AntiAliasedFill | ImDrawListFlags_AntiAliasedLines);
  const int cellsX = int(camera_.width) / 2 + 1, cellsY = int(camera_.height) / 2 + 1;
  std::vector<std::uint8_t> taken(std::size_t(cellsX) * std::size_t(cellsY), 0);
  std::size_t budget = 200000;  // points per frame; beyond that the colours show the handle
  for (std::size_t g = 0; g < session_.state().handles.size() && budget > 0; ++g) {
    const bool current = int(g) == session_.state().currentHandle;
    const ImU32 fill = current ? IM_COL32(255, 170, 60, 255) : IM_COL32(220, 130, 50, 220);
    for (auto v : session_.state().handles[g].vertices) {
      if (budget == 0) break;
      --budget;
      const glm::dvec3 p = at(pose, v);
      if (glm::dot(glm::dvec3(vertexNormals_[v]), camera_.eye - p) < 0) continue;
      // A sliced volume shows only the vertices of the faces drawn (no normal: cut away or
      // inside the solid).
      if (slice_.on() && vertexNormals_[v] == glm::vec3(0.0f)) continue;
      const glm::dvec3 s = camera_.project(p);
      if (s.z < 0 || s.z > 1 || s.x < 0 || s.y < 0 || s.x >= camera_.width || s.y >= camera_.height)
        continue;
      std::uint8_t& cell =
          taken[std::size_t(int(s.y) / 2) * std::size_t(cellsX) + std::size_t(int(s.x) / 2)];
      if (cell) continue;
      cell = 1;
      const float x = float(s.x), y = float(s.y);
      draw->AddRectFilled({x - 3.0f, y - 3.0f}, {x + 3.0f, y + 3.0f}, IM_COL32(60, 30, 0, 255));
      draw->AddRectFilled({x - 2.0f, y - 2.0f}, {x + 2.0f, y + 2.0f}, fill);
    }
  }
  draw->Flags = aa;
}

void EditorApp::drawDistortion(ImDrawList* draw) {
  const arap::Positions& pose = session_.pose();
  if (distortionVersion_ != poseVersion_ || vertexEnergy_.size() != std::size_t(pose.rows())) {
    if (!distortionStep_) distortionStep_ = arap::makeCpuLocalStep(session_.model());
    vertexEnergy_ = vertexEnergies(session_.model(), *distortionStep_, pose);
    distortionVersion_ = poseVersion_;
  }
  // Colours scale with the 98th percentile, so that one spike does not wash out the rest.
  std::vector<double> sorted = vertexEnergy_;
  const std::size_t k = sorted.empty() ? 0 : (sorted.size() - 1) * 98 / 100;
  if (!sorted.empty()) std::nth_element(sorted.begin(), sorted.begin() + long(k), sorted.end());
  const double scale = sorted.empty() || sorted[k] <= 0 ? 1.0 : sorted[k];
  const bool flat = sorted.empty() || sorted[k] <= 0;

  // Front-facing triangles, far to near (painter's order): the map is drawn without a depth
  // buffer, translucent over the shaded mesh.
  const arap::Triangles& t = surface();
  const std::size_t n = std::size_t(pose.rows());
  std::vector<glm::dvec3> screen(n);
  for (std::size_t v = 0; v < n; ++v) screen[v] = camera_.project(at(pose, v));
  std::vector<std::pair<double, Eigen::Index>> order;
  order.reserve(std::size_t(t.rows()));
  for (Eigen::Index f = 0; f < t.rows(); ++f) {
    const glm::dvec3 &a = screen[t(f, 0)], &b = screen[t(f, 1)], &c = screen[t(f, 2)];
    if (a.z < 0 || b.z < 0 || c.z < 0 || a.z > 1 || b.z > 1 || c.z > 1) continue;
    // Seen from the front a triangle turns counter-clockwise, which on a y-down screen makes
    // this signed area negative.
    const double area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    if (area >= 0) continue;
    order.push_back({a.z + b.z + c.z, f});
  }
  std::sort(order.begin(), order.end(),
            [](const auto& x, const auto& y) { return x.first > y.first; });
  std::vector<ImU32> colours(n);
  for (std::size_t v = 0; v < n; ++v) {
    float rgb[3];
    distortionColour(flat ? 0.0 : vertexEnergy_[v] / scale, rgb);
    colours[v] = ImGui::ColorConvertFloat4ToU32({rgb[0], rgb[1], rgb[2], 0.78f});
  }
  const ImVec2 uv = ImGui::GetFontTexUvWhitePixel();
  constexpr std::size_t kBatch = 8000;  // triangles per reservation (16-bit indices)
  for (std::size_t begin = 0; begin < order.size(); begin += kBatch) {
    const std::size_t count = std::min(kBatch, order.size() - begin);
    draw->PrimReserve(int(count * 3), int(count * 3));
    for (std::size_t i = begin; i < begin + count; ++i) {
      const Eigen::Index f = order[i].second;
      for (int c = 0; c < 3; ++c) {
        const std::uint32_t v = t(f, c);
        draw->PrimWriteIdx(ImDrawIdx(draw->_VtxCurrentIdx));
        draw->PrimWriteVtx(px(screen[v]), uv, colours[v]);
      }
    }
  }
  // The legend, beside the status line.
  const float h = float(camera_.height);
  const float x0 = float(camera_.width) * 0.5f - 100.0f, y0 = h - ImGui::GetFrameHeight() - 18;
  for (int i = 0; i < 50; ++i) {
    float rgb[3];
    distortionColour(i / 49.0, rgb);
    draw->AddRectFilled({x0 + i * 4.0f, y0}, {x0 + i * 4.0f + 4.0f, y0 + 10},
                        ImGui::ColorConvertFloat4ToU32({rgb[0], rgb[1], rgb[2], 1.0f}));
  }
  char label[64];
  std::snprintf(label, sizeof label, "0 .. %.2g per vertex", scale);
  draw->AddText({x0 + 205.0f, y0 - 3}, IM_COL32(235, 235, 235, 255), label);
}

void EditorApp::drawGizmo(ImDrawList* draw) {
  const Gizmo g = tools_.gizmo();
  if (!g.visible) return;
  const ImVec2 c{float(g.centerPx.x), float(g.centerPx.y)};
  for (int a = 0; a < 3; ++a) {
    const bool active = tools_.gizmoAxis() == a;
    std::vector<ImVec2> ring;
    for (const auto& p : g.ringPx[a]) ring.push_back({float(p.x), float(p.y)});
    const float ringWidth = active && tools_.ringDrag() ? 3.5f : 1.5f;
    draw->AddPolyline(ring.data(), int(ring.size()), (kAxisColours[a] & 0x00FFFFFF) | 0xC0000000,
                      ImDrawFlags_Closed, ringWidth);
  }
  for (int a = 0; a < 3; ++a) {
    const ImVec2 tip{float(g.tipPx[a].x), float(g.tipPx[a].y)};
    const float width = tools_.gizmoAxis() == a && !tools_.ringDrag() ? 4.0f : 2.0f;
    draw->AddLine(c, tip, kAxisColours[a], width);
    draw->AddCircleFilled(tip, 5.0f, kAxisColours[a]);
  }
  draw->AddCircle(c, 4.0f, IM_COL32(255, 255, 255, 200));
  // Where a replay can grab each part: the centre, each arrow at 60 % of its length, and each
  // ring at its corner farthest from the arrows.
  const auto note = [&](const std::string& label, glm::dvec2 p) {
    widgets_.noteRect(label, {float(p.x) - 1, float(p.y) - 1}, {float(p.x) + 1, float(p.y) + 1});
  };
  const char* names[3] = {"x", "y", "z"};
  note("gizmo/centre", g.centerPx);
  for (int a = 0; a < 3; ++a) {
    note(std::string("gizmo/arrow/") + names[a], g.centerPx + 0.6 * (g.tipPx[a] - g.centerPx));
    double best = -1;
    glm::dvec2 free(0.0);
    for (const auto& p : g.ringPx[a]) {
      double nearest = 1e300;
      for (int b = 0; b < 3; ++b) {
        const glm::dvec2 axis = g.tipPx[b] - g.centerPx;
        const double len2 = std::max(glm::dot(axis, axis), 1e-12);
        const double s = glm::clamp(glm::dot(p - g.centerPx, axis) / len2, 0.0, 1.0);
        nearest = std::min(nearest, glm::length(p - (g.centerPx + s * axis)));
      }
      if (nearest > best) best = nearest, free = p;
    }
    note(std::string("gizmo/ring/") + names[a], free);
  }
}

void EditorApp::drawBrush(ImDrawList* draw) {
  const glm::dvec2 c = tools_.cursor();
  // Over a panel a click is the panel's: no brush there.
  if (tools_.mode() != ToolMode::BrushStroke && wantsMouse(c.x, c.y)) return;
  const ToolController::BrushAction action = tools_.brushAction();
  const ImU32 colour = action.erase    ? IM_COL32(240, 90, 80, 255)
                       : action.handle ? IM_COL32(255, 170, 60, 255)
                                       : IM_COL32(80, 230, 120, 255);
  const ImVec2 centre{float(c.x), float(c.y)};
  const float radius = float(tools_.brushRadius());
  draw->AddCircle(centre, radius, IM_COL32(0, 0, 0, 140), 64, 3.5f);
  draw->AddCircle(centre, radius, colour, 64, 1.5f);
  draw->AddCircleFilled(centre, 1.5f, colour);
}

void EditorApp::requestScreenshot() {
  if (screenshotAt_ < 0) screenshotAt_ = frame_ + 1;
}

bool EditorApp::screenshotFrame() {
  if (screenshotAt_ == frame_ && !screenshotPath_.empty()) ++screenshotAt_;
  return screenshotAt_ == frame_;
}

void EditorApp::reportScreenshot(const arap::Result<void>& written) {
  if (screenshotAt_ != frame_ || screenshotPath_.empty()) {
    // A replay's screenshot event: its errors go to stderr.
    if (!written) std::fprintf(stderr, "%s\n", written.error().message.c_str());
    return;
  }
  std::error_code ec;
  if (written && !fs::exists(screenshotFile_, ec)) {
    // The swapchain was made again and the frame dropped: the next one is taken.
    ++screenshotAt_;
    return;
  }
  screenshotAt_ = -1;
  if (written)
    setStatus("saved screenshot " + screenshotFile_.string());
  else
    setStatus("screenshot: " + written.error().message, true);
}

arap::Result<fs::path> EditorApp::nextScreenshotPath() const {
  const fs::path scenario(panels_.scenarioPath);
  const fs::path& mesh = session_.meshPath();
  std::error_code ec;
  fs::path folder, stem;
  if (scenario.is_absolute()) {
    folder = scenario.parent_path();
    stem = scenario.stem();
  } else if (mesh.is_absolute()) {
    folder = mesh.parent_path();
    stem = mesh.stem();
  } else {
    folder = fs::current_path(ec);
    if (ec) return arap::makeError("screenshot: no working folder (" + ec.message() + ")");
    stem = mesh.stem();  // "tube" for the built-in tube
  }
  if (stem.empty()) stem = "arap";
  constexpr int kMaxShots = 9999;
  for (int i = 1; i <= kMaxShots; ++i) {
    char suffix[32];
    std::snprintf(suffix, sizeof suffix, "_screenshot_%03d.png", i);
    const fs::path candidate = folder / (stem.string() + suffix);
    // A dangling link counts as taken: writing through it would create its target.
    if (!fs::exists(fs::symlink_status(candidate, ec))) return candidate;
  }
  return arap::makeError("screenshot: " + folder.string() + " already holds " +
                         std::to_string(kMaxShots) + " screenshots of " + stem.string());
}

}  // namespace engine::ui
