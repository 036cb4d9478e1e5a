// Editing volumes and planar meshes without a window: the session builds the model in the
// dimension the scenario and mesh call for, a planar model gets a top view that does not orbit
// and handles that stay in the plane, and a tetrahedral bar bent 40° by the tools (lasso,
// handle box, gizmo turn) keeps every tet the right way round while its interior follows.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>

#include "arap/generate.hpp"
#include "arap/local_step.hpp"
#include "arap/mesh_io.hpp"
#include "arap/test_support.hpp"
#include "engine/render/camera.hpp"
#include "engine/ui/camera_control.hpp"
#include "engine/ui/edit_session.hpp"
#include "engine/ui/keys.hpp"
#include "engine/ui/tools.hpp"

namespace engine::ui {
namespace {

EditSession cpuSession() {
  return EditSession([](const arap::ArapModel& model,
                        const std::string&) -> arap::Result<std::unique_ptr<arap::LocalStep>> {
    return arap::makeCpuLocalStep(model);
  });
}

/// The editor's ToolHost without a window: a CPU session, a 640×400 home view (orthographic
/// for a planar model, as EditorApp makes it).
class SessionHost : public ToolHost {
 public:
  explicit SessionHost(Document doc) : session_(cpuSession()) {
    opened = session_.open(std::move(doc), "cpu");
    homeView();
  }
  render::Camera& camera() override { return camera_; }
  void homeView() override {
    camera_ = render::homeView(render::boundsOf(rest().positions), 640, 400);
    camera_.orthographic = planar();
  }
  const arap::Mesh& rest() const override { return session_.model().rest; }
  const arap::Positions& pose() const override { return session_.pose(); }
  EditState& state() override { return session_.state(); }
  void stateChanged() override { session_.stateChanged(); }
  void commit(const std::string& name, const EditState& before,
              const arap::Positions& poseBefore) override {
    session_.commit(name, before, poseBefore);
  }
  void undo() override { session_.undo(); }
  void redo() override { session_.redo(); }
  bool planar() const override { return session_.model().dimension == 2; }

  EditSession& session() { return session_; }
  glm::dvec2 pixelOf(const glm::dvec3& p) const { return glm::dvec2(camera_.project(p)); }
  glm::dvec2 pixelOf(Eigen::Index v) const {
    const auto& p = rest().positions;
    return pixelOf({p(v, 0), p(v, 1), p(v, 2)});
  }

  arap::Result<void> opened;

 private:
  EditSession session_;
  render::Camera camera_;
};

Document documentOf(arap::Mesh mesh, arap::EnergyType energy, int dimension) {
  Document doc;
  doc.mesh = std::move(mesh);
  doc.energy = energy;
  doc.weights = arap::WeightType::Cotan;
  doc.dimension = dimension;
  doc.meshPath = "generated";
  return doc;
}

void drag(ToolController& tools, const glm::dvec2& from, const glm::dvec2& to, int mods = 0,
          int button = kMouseLeft) {
  tools.onCursor(from.x, from.y);
  tools.onMouseButton(button, kPress, mods);
  for (int k = 1; k <= 8; ++k) {
    const glm::dvec2 p = from + (to - from) * (k / 8.0);
    tools.onCursor(p.x, p.y);
  }
  tools.onMouseButton(button, kRelease, mods);
}

double signedVolume(const arap::Positions& p, const arap::Tetrahedra& t, Eigen::Index e) {
  const Eigen::Vector3d a = p.row(t(e, 0)), b = p.row(t(e, 1)), c = p.row(t(e, 2)),
                        d = p.row(t(e, 3));
  return (b - a).cross(c - a).dot(d - a) / 6.0;
}

TEST(OrthographicCamera, ParallelRaysThatKeepTheTargetPlaneScale) {
  const render::Bounds box{{-1.0, -0.5, 0.0}, {1.0, 0.5, 0.0}};
  render::Camera ortho = render::homeView(box, 640, 400);
  render::Camera persp = ortho;
  ortho.orthographic = true;
  // Points above one another land on one pixel without perspective, apart with it.
  const glm::dvec3 low(0.7, 0.3, 0.0), high(0.7, 0.3, 0.4);
  EXPECT_LT(glm::length(glm::dvec2(ortho.project(low)) - glm::dvec2(ortho.project(high))), 1e-9);
  EXPECT_GT(glm::length(glm::dvec2(persp.project(low)) - glm::dvec2(persp.project(high))), 1.0);
  // In the target's plane both views agree.
  EXPECT_LT(glm::length(glm::dvec2(ortho.project(low)) - glm::dvec2(persp.project(low))), 1e-9);
  // A pixel's ray runs straight down the view and through what projects there.
  const glm::dvec2 px = glm::dvec2(ortho.project(low));
  const render::Ray ray = ortho.unproject(px);
  EXPECT_LT(glm::length(ray.direction - glm::dvec3(0, 0, -1)), 1e-12);
  const glm::dvec3 v = low - ray.origin;
  EXPECT_LT(glm::length(v - glm::dot(v, ray.direction) * ray.direction), 1e-9);
  // Depth grows away from the eye, within [0, 1] between the planes.
  const double zLow = ortho.project(low).z, zHigh = ortho.project(high).z;
  EXPECT_LT(zHigh, zLow);
  EXPECT_GT(zHigh, 0.0);
  EXPECT_LT(zLow, 1.0);
  // Zooming towards a point keeps it under the cursor and scales the view.
  const glm::dvec3 focus(-0.6, 0.2, 0.0);
  const glm::dvec2 before = glm::dvec2(ortho.project(focus));
  const double h = ortho.orthoHalfHeight();
  zoom(ortho, 3.0, focus);
  EXPECT_LT(glm::length(glm::dvec2(ortho.project(focus)) - before), 1e-9);
  EXPECT_NEAR(ortho.orthoHalfHeight(), h * std::pow(0.85, 3.0), 1e-12);
}

TEST(VolumeEdit, DocumentsResolveTheirDimension) {
  test::TempDir dir;
  ASSERT_TRUE(arap::writeMesh(dir / "flat.obj", arap::makePlanarL(8)));
  ASSERT_TRUE(arap::writeMesh(dir / "bar.mesh", arap::makeTetBar(8, 2, 2)));
  auto flat = readDocument(dir / "flat.obj", {});
  ASSERT_TRUE(flat) << flat.error().message;
  EXPECT_EQ(flat->dimension, 2);
  auto bar = readDocument(dir / "bar.mesh", {});
  ASSERT_TRUE(bar) << bar.error().message;
  EXPECT_EQ(bar->dimension, 3);
  EXPECT_GT(bar->mesh.tetrahedra.rows(), 0);

  // A scenario asking for 2D on a volume is refused with the scenario's name, as the CLI does.
  test::writeText(dir / "bad.json",
                  R"({"mesh": "bar.mesh", "dimension": 2, "energy": "elements",
                      "fixed": [0], "handles": []})");
  auto bad = readDocument(dir / "bad.json", {});
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().message.rfind((dir / "bad.json").string() + ": ", 0), 0u)
      << bad.error().message;
  test::writeText(dir / "rims.json",
                  R"({"mesh": "bar.mesh", "energy": "spokes_and_rims", "fixed": [0],
                      "handles": []})");
  EXPECT_FALSE(readDocument(dir / "rims.json", {}));
  test::writeText(dir / "ok.json",
                  R"({"mesh": "flat.obj", "energy": "elements", "fixed": [0], "handles": []})");
  auto ok = readDocument(dir / "ok.json", {});
  ASSERT_TRUE(ok) << ok.error().message;
  EXPECT_EQ(ok->dimension, 2);
}

TEST(VolumeEdit, VolumeSavesItsTetsAndRefusesSurfaceEnergies) {
  SessionHost host(documentOf(arap::makeTetBar(8, 2, 2), arap::EnergyType::Elements, 3));
  ASSERT_TRUE(host.opened) << host.opened.error().message;
  EditSession& session = host.session();
  const arap::Scenario bend = arap::makeBendScenario(session.model().rest);
  const EditState before = session.state();
  session.state() = fromConstraints(bend.constraints, session.model().rest.vertexCount());
  session.commit("bend", before, session.pose());
  session.solver().poll(true);
  session.solver().converge(1e-6, 500);

  test::TempDir dir;
  ASSERT_TRUE(session.saveMesh(dir / "bent.mesh"));
  auto saved = arap::readMesh(dir / "bent.mesh");
  ASSERT_TRUE(saved) << saved.error().message;
  EXPECT_EQ(saved->tetrahedra, session.model().rest.tetrahedra);
  EXPECT_LT((saved->positions - session.pose()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_GT((saved->positions - session.model().rest.positions).cwiseAbs().maxCoeff(), 0.1);

  auto refused = session.configure(arap::EnergyType::SrArap, arap::WeightType::Cotan, "cpu");
  ASSERT_FALSE(refused);
  EXPECT_FALSE(refused.error().message.empty());
  EXPECT_EQ(session.model().energyType, arap::EnergyType::Elements);
  ASSERT_TRUE(session.configure(arap::EnergyType::Spokes, arap::WeightType::Cotan, "cpu"));
  EXPECT_EQ(session.model().energyType, arap::EnergyType::Spokes);
}

TEST(PlanarEdit, TopViewWithoutOrbitAndHandlesInThePlane) {
  SessionHost host(documentOf(arap::makePlanarL(16), arap::EnergyType::Spokes, 2));
  ASSERT_TRUE(host.opened) << host.opened.error().message;
  EXPECT_TRUE(host.camera().orthographic);
  ToolController tools(host);

  // A right drag would orbit a 3D view; the planar one stays as it is.
  const render::Camera home = host.camera();
  drag(tools, {300, 200}, {380, 150}, 0, kMouseRight);
  EXPECT_EQ(host.camera().eye, home.eye);
  EXPECT_EQ(host.camera().up, home.up);

  // Fix the arm's end (x > 1.7), a handle at the leg's tip (y > 1.8).
  tools.onKey(kKeyR, kPress, 0);
  for (glm::dvec3 p : {glm::dvec3(-0.2, -0.2, 0), glm::dvec3(1.7, -0.2, 0), glm::dvec3(1.7, 2.2, 0),
                       glm::dvec3(-0.2, 2.2, 0)})
    drag(tools, host.pixelOf(p), host.pixelOf(p));
  tools.onKey(kKeyEnter, kPress, 0);
  for (Eigen::Index v = 0; v < host.rest().positions.rows(); ++v)
    ASSERT_EQ(host.state().region[std::size_t(v)] != 0, host.rest().positions(v, 0) < 1.7) << v;
  tools.onKey(kKeyC, kPress, 0);
  drag(tools, host.pixelOf({-0.2, 1.8, 0}), host.pixelOf({0.7, 2.2, 0}));
  tools.onKey(kKeyC, kRelease, 0);
  ASSERT_EQ(host.state().handles.size(), 1u);
  ASSERT_FALSE(host.state().handles[0].vertices.empty());

  // Drag a handle vertex: it moves in x and y only.
  const auto v = host.state().handles[0].vertices.front();
  drag(tools, host.pixelOf(v), host.pixelOf(v) + glm::dvec2(60, 30));
  const Eigen::Vector3d t = host.state().handles[0].transform.translate;
  EXPECT_GT(std::abs(t.x()), 0.1);
  EXPECT_GT(std::abs(t.y()), 0.05);
  EXPECT_EQ(t.z(), 0.0);

  // Shift on the x arrow turns about z, not about x (which would lift the leg off the plane).
  const Gizmo g = tools.gizmo();
  ASSERT_TRUE(g.visible);
  const glm::dvec2 onArrow = g.centerPx + 0.7 * (g.tipPx[0] - g.centerPx);
  drag(tools, onArrow, onArrow + glm::dvec2(40, 0), kModShift);
  const arap::RigidTransform& turned = host.state().handles[0].transform;
  EXPECT_TRUE(turned.axis.isApprox(Eigen::Vector3d::UnitZ())) << turned.axis.transpose();
  EXPECT_NEAR(turned.degrees, 20.0, 1e-9);

  host.session().solver().poll(true);
  host.session().solver().converge(1e-8, 1000);
  const arap::Positions& pose = host.pose();
  EXPECT_GT((pose - host.rest().positions).cwiseAbs().maxCoeff(), 0.1);
  EXPECT_EQ(pose.col(2).cwiseAbs().maxCoeff(), 0.0);
}

TEST(VolumeEdit, BrushPaintsThroughTheSolid) {
  SessionHost host(documentOf(arap::makeTetBar(8, 2, 2), arap::EnergyType::Elements, 3));
  ASSERT_TRUE(host.opened) << host.opened.error().message;
  ToolController tools(host);
  tools.onKey(kKeyB, kPress, 0);
  tools.setBrushRadius(60);
  drag(tools, host.pixelOf({0.1, 0, 0.125}), host.pixelOf({0.9, 0, 0.125}));
  const auto& region = host.state().region;
  ASSERT_EQ(region.size(), host.rest().vertexCount());
  bool bottom = false, interior = false;
  const arap::Positions& p = host.rest().positions;
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    if (!region[std::size_t(i)]) continue;
    bottom |= p(i, 2) < -0.12;
    interior |= std::abs(p(i, 1)) < 0.01 && std::abs(p(i, 2)) < 0.01;
  }
  EXPECT_TRUE(bottom) << "the far side under the brush stays fixed";
  EXPECT_TRUE(interior) << "the inside under the brush stays fixed";
}

// The editor's replay of the issue: lasso the bar but its left end, make the right end's
// visible vertices a handle, turn it 40° with the gizmo, converge.
TEST(VolumeEdit, TetBarBentFortyDegreesByTheTools) {
  SessionHost host(documentOf(arap::makeTetBar(16, 4, 4), arap::EnergyType::Elements, 3));
  ASSERT_TRUE(host.opened) << host.opened.error().message;
  const arap::Mesh& rest = host.rest();
  ToolController tools(host);

  // The lasso's left edge between the layers x = −0.75 and −0.625, seen in perspective.
  double leftOfCut = -1e9, rightOfCut = 1e9;
  for (Eigen::Index v = 0; v < rest.positions.rows(); ++v) {
    const double px = host.pixelOf(v).x;
    if (rest.positions(v, 0) < -0.7)
      leftOfCut = std::max(leftOfCut, px);
    else
      rightOfCut = std::min(rightOfCut, px);
  }
  ASSERT_LT(leftOfCut, rightOfCut);
  const double cut = 0.5 * (leftOfCut + rightOfCut);
  const double top = host.pixelOf({0, 0.4, 0}).y, bottom = host.pixelOf({0, -0.4, 0}).y;
  const double right = host.pixelOf({1.3, 0, 0}).x;
  tools.onKey(kKeyR, kPress, 0);
  for (glm::dvec2 p : {glm::dvec2(cut, top), glm::dvec2(right, top), glm::dvec2(right, bottom),
                       glm::dvec2(cut, bottom)})
    drag(tools, p, p);
  tools.onKey(kKeyEnter, kPress, 0);
  const auto& region = host.state().region;
  ASSERT_EQ(region.size(), rest.vertexCount());
  for (Eigen::Index v = 0; v < rest.positions.rows(); ++v)
    ASSERT_EQ(region[std::size_t(v)] != 0, rest.positions(v, 0) > -0.7) << v;

  // The handle: the right end's vertices seen from above (boundary vertices only).
  tools.onKey(kKeyC, kPress, 0);
  drag(tools, host.pixelOf({0.85, 0.3, 0.125}), host.pixelOf({1.3, -0.3, 0.125}));
  tools.onKey(kKeyC, kRelease, 0);
  ASSERT_EQ(host.state().handles.size(), 1u);
  std::set<std::uint32_t> boundary;
  for (Eigen::Index f = 0; f < rest.triangles.rows(); ++f)
    for (int c = 0; c < 3; ++c) boundary.insert(rest.triangles(f, c));
  const auto& handle = host.state().handles[0].vertices;
  ASSERT_GE(handle.size(), 10u);
  for (auto v : handle) {
    EXPECT_TRUE(boundary.count(v)) << v;
    EXPECT_GT(rest.positions(v, 0), 0.8);
  }

  // The bend rule's pose: the handle dragged 25 % of the length along +y (in the view plane,
  // which is z = const from above), then the z ring of the gizmo turned 40°.
  // Pressed on the handle vertex nearest the gizmo's centre, clear of its rings.
  const glm::dvec2 centre = tools.gizmo().centerPx;
  const auto v0 = *std::min_element(handle.begin(), handle.end(), [&](auto a, auto b) {
    return glm::length(host.pixelOf(a) - centre) < glm::length(host.pixelOf(b) - centre);
  });
  const glm::dvec3 p0(rest.positions(v0, 0), rest.positions(v0, 1), rest.positions(v0, 2));
  tools.onCursor(host.pixelOf(p0).x, host.pixelOf(p0).y);
  tools.onMouseButton(kMouseLeft, kPress, 0);
  ASSERT_EQ(tools.mode(), ToolMode::MoveHandle);
  tools.onCursor(host.pixelOf(p0 + glm::dvec3(0, 0.5, 0)).x,
                 host.pixelOf(p0 + glm::dvec3(0, 0.5, 0)).y);
  tools.onMouseButton(kMouseLeft, kRelease, 0);
  const arap::RigidTransform& t = host.state().handles[0].transform;
  EXPECT_LT((t.translate - Eigen::Vector3d(0, 0.5, 0)).norm(), 1e-9);
  const Gizmo g = tools.gizmo();
  ASSERT_TRUE(g.visible);
  // The z ring faces the camera: a circle about the gizmo's centre on the screen. Pressed at
  // its lower left (away from the arrows) and dragged along it; screen angles grow clockwise.
  const glm::dvec2 start = g.ringPx[2][Gizmo::kRingSegments * 5 / 8] - g.centerPx;
  const double radius = glm::length(start), from = std::atan2(start.y, start.x);
  tools.onCursor(g.centerPx.x + start.x, g.centerPx.y + start.y);
  tools.onMouseButton(kMouseLeft, kPress, 0);
  ASSERT_TRUE(tools.ringDrag());
  for (int k = 1; k <= 16; ++k) {
    const double a = from - 40.0 * std::numbers::pi / 180.0 * k / 16.0;
    tools.onCursor(g.centerPx.x + radius * std::cos(a), g.centerPx.y + radius * std::sin(a));
  }
  tools.onMouseButton(kMouseLeft, kRelease, 0);
  EXPECT_TRUE(t.axis.isApprox(Eigen::Vector3d::UnitZ())) << t.axis.transpose();
  EXPECT_NEAR(t.degrees, 40.0, 1e-6);

  SolverDriver& solver = host.session().solver();
  solver.poll(true);
  solver.converge(1e-7, 3000);
  EXPECT_TRUE(solver.converged());
  const arap::Positions& pose = host.pose();

  // The handle is where the gizmo put it.
  for (auto v : handle) {
    const Eigen::Vector3d want = t.apply(rest.positions.row(v).transpose());
    EXPECT_LT((Eigen::Vector3d(pose.row(v)) - want).norm(), 1e-6) << v;
  }
  // No tet turns inside out or flattens.
  const arap::Tetrahedra& tets = rest.tetrahedra;
  double smallest = 1e9;
  for (Eigen::Index e = 0; e < tets.rows(); ++e) {
    const double before = signedVolume(rest.positions, tets, e);
    const double after = signedVolume(pose, tets, e);
    ASSERT_GT(before, 0.0);
    smallest = std::min(smallest, after / before);
  }
  EXPECT_GT(smallest, 0.5) << "a tet inverted or nearly flattened";
  // The interior follows the surface: each cross-section's interior vertices moved, and their
  // centroid stays with the boundary's (the bend does not leave the inside behind).
  for (int i = 8; i < 16; ++i) {  // x = 1 is all end face
    const double x = -1.0 + 2.0 * i / 16.0;
    Eigen::Vector3d inner = Eigen::Vector3d::Zero(), outer = Eigen::Vector3d::Zero();
    int nInner = 0, nOuter = 0;
    double moved = 1e9;
    for (Eigen::Index v = 0; v < rest.positions.rows(); ++v) {
      if (std::abs(rest.positions(v, 0) - x) > 1e-9) continue;
      if (boundary.count(std::uint32_t(v))) {
        outer += pose.row(v).transpose(), ++nOuter;
      } else {
        inner += pose.row(v).transpose(), ++nInner;
        moved = std::min(moved, (pose.row(v) - rest.positions.row(v)).norm());
      }
    }
    ASSERT_GT(nInner, 0);
    EXPECT_GT(moved, 0.1) << "interior at x = " << x;
    EXPECT_LT((inner / nInner - outer / nOuter).norm(), 0.01) << "x = " << x;
  }
}

}  // namespace
}  // namespace engine::ui
