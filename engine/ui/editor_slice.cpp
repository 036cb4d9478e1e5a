// The editor's slice of a volume (slice.hpp): K or the View section's switch turns it on
// across the axis closest to the view direction; the tets behind the plane are drawn as a solid
// of their own mesh, made again whenever the set of kept tets changes (the pose moved tets
// across the plane, or the plane moved), and given the pose otherwise.
#include <algorithm>
#include <cstdio>

#include <imgui.h>

#include "arap/trace.hpp"
#include "engine/ui/editor_app.hpp"

namespace engine::ui {

namespace {

const char* kSliceSides[] = {"+x side", "-x side", "+y side", "-y side", "+z side", "-z side"};

}  // namespace

void EditorApp::toggleSlice() {
  if (!slice_.available()) {
    setStatus("slice: only a volume (a mesh with tets) can be sliced", true);
    return;
  }
  slice_.setOn(!slice_.on(), facingPlane(camera_, poseBounds_));
  sliceDirty_ = true;
}

void EditorApp::retire(std::unique_ptr<render::RenderMesh> mesh) {
  if (mesh) retiredMeshes_.push_back({std::move(mesh), frame_ - 1});
}

void EditorApp::freeRetiredMeshes() {
  // Called after waitForFrame: the frames up to frame_ − kFramesInFlight have finished. One
  // frame more of margin costs a mesh's memory for a frame and covers a frame not submitted.
  const int inFlight = int(Presenter::kFramesInFlight);
  std::erase_if(retiredMeshes_,
                [&](const RetiredMesh& r) { return frame_ - r.lastFrame > inFlight; });
}

void EditorApp::updateSlice() {
  if (!slice_.on()) {
    retire(std::move(sliceMesh_));
    return;
  }
  arap::trace::Scope scope("slice", "frame");
  const arap::Mesh& rest = session_.model().rest;
  if (rest.tetrahedra.rows() == 0 || rest.vertexCount() != renderMesh_->vertexCount()) {
    // The model is not the volume drawn (a file that did not open as one).
    slice_.setOn(false);
    retire(std::move(sliceMesh_));
    return;
  }
  if (slice_.update(rest, session_.pose()) || !sliceMesh_) {
    arap::Mesh drawn;
    drawn.positions = rest.positions;  // the rest wireframe of the cut solid
    drawn.triangles = slice_.faces();
    // Every tet cut away: one degenerate face stands for none (a mesh needs a triangle).
    if (drawn.triangles.rows() == 0) drawn.triangles = arap::Triangles::Zero(1, 3);
    retire(std::move(sliceMesh_));
    sliceMesh_ = std::make_unique<render::RenderMesh>(presenter_->renderer(), drawn);
    if (flags_.size() == std::size_t(rest.vertexCount())) sliceMesh_->setFlags(flags_);
  }
  sliceMesh_->setPositions(session_.pose());
}

void EditorApp::drawSliceControls() {
  SlicePlane plane = slice_.plane();
  int side = 2 * plane.axis + (plane.flip ? 1 : 0);
  const int axis = plane.axis;
  if (comboNoted(widgets_, "cut away", side, kSliceSides, 6)) {
    plane.axis = side / 2;
    plane.flip = side % 2 == 1;
    // Another axis: the plane starts through the middle of the pose along it.
    if (plane.axis != axis) plane.at = poseBounds_.center()[plane.axis];
  }
  // The pose's extent along the axis: the plane anywhere from cutting nothing to everything.
  float at = float(plane.at);
  ImGui::SliderFloat("slice at", &at, float(poseBounds_.min[plane.axis]),
                     float(poseBounds_.max[plane.axis]), "%.3f");
  if (ImGui::IsItemEdited()) plane.at = at;
  widgets_.note("slice at");
  ImGui::TextDisabled("%zu tets kept, %zu cut faces", slice_.keptCount(), slice_.cutFaceCount());
  if (plane.axis != slice_.plane().axis || plane.flip != slice_.plane().flip ||
      plane.at != slice_.plane().at) {
    slice_.setPlane(plane);
    sliceDirty_ = true;
  }
}

}  // namespace engine::ui
