// The editor's "converged" means what `arap deform` means: a drag, then frames with no input
// (no converge event, so the solver stops by its own rule), a save, and `arap deform` of the
// saved scenario from the rest pose gives the saved mesh. A stopping rule judged on the few
// iterations after the drag's last change stopped three iterations in, 2e-2 of the diagonal
// away, on a sheet like this one.
#include <cmath>
#include <sstream>

#include <gtest/gtest.h>

#include "arap/mesh_io.hpp"
#include "arap/scenario.hpp"
#include "arap/test_support.hpp"
#include "engine/render/camera.hpp"
#include "ui/editor_support.hpp"

namespace {

using test::runEditor;
using test::ScriptBuilder;

// A flat n × n sheet on [0, 1]² in the plane z = 0, two triangles a cell.
arap::Mesh makeSheet(int n) {
  arap::Mesh m;
  m.positions.resize(n * n, 3);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x)
      m.positions.row(y * n + x) << x / double(n - 1), y / double(n - 1), 0.0;
  m.triangles.resize(2 * (n - 1) * (n - 1), 3);
  int f = 0;
  for (int y = 0; y + 1 < n; ++y)
    for (int x = 0; x + 1 < n; ++x) {
      const int a = y * n + x, b = a + 1, c = a + n, d = c + 1;
      m.triangles.row(f++) << a, b, d;
      m.triangles.row(f++) << a, d, c;
    }
  return m;
}

// With the CPU step, and with the GPU step (lavapipe here), whose float round-off the solve
// reaches before the tolerance: there the CPU step finishes it in double.
class ConvergeReplay : public ::testing::TestWithParam<std::string> {};

TEST_P(ConvergeReplay, SavedMeshIsWhatDeformGivesForTheSavedScenario) {
  test::TempDir dir;
  const int w = 1280, h = 800, n = 21;
  const arap::Mesh sheet = makeSheet(n);
  ASSERT_TRUE(arap::writeMesh(dir / "sheet.obj", sheet).ok());
  const auto camera = engine::render::homeView(engine::render::boundsOf(sheet.positions), w, h);
  const auto px = [&](double x, double y) { return glm::dvec2(camera.project({x, y, 0})); };

  ScriptBuilder s;
  // Region: everything above the two bottom rows, which become fixed.
  s.key("R");
  ++s.frame;
  const glm::dvec2 a = px(-0.05, 1.05), b = px(1.05, 0.07);
  for (glm::dvec2 p : {a, glm::dvec2(b.x, a.y), b, glm::dvec2(a.x, b.y)}) s.click(p);
  s.key("ENTER");
  ++s.frame;
  // Handle: the two top corners, one group (C held, a small rectangle round each).
  s.key("C");
  for (double x : {0.0, 1.0}) {
    const glm::dvec2 c = px(x, 1.0);
    s.move(c - glm::dvec2(8, 8));
    s.button("press");
    ++s.frame;
    s.move(c + glm::dvec2(8, 8));
    ++s.frame;
    s.button("release");
    ++s.frame;
  }
  s.key("C", "release");
  ++s.frame;
  // Drag the top right corner 120 px right and 60 px up, in six steps.
  const glm::dvec2 g = px(1.0, 1.0);
  s.move(g);
  s.button("press");
  ++s.frame;
  for (int i = 1; i <= 6; ++i, ++s.frame) s.move(g + glm::dvec2(20.0 * i, -10.0 * i));
  s.button("release");
  // Then 60 frames of nothing: the solver runs until its own rule stops it.
  s.frame += 60;
  s.file("save_mesh", dir / "edited.obj");
  s.file("save_scenario", dir / "edited.json");
  ++s.frame;
  s.quit();
  test::writeText(dir / "script.json", s.json(w, h));

  auto r = runEditor("'" + (dir / "sheet.obj").string() + "' --backend " + GetParam() +
                     " --replay '" + (dir / "script.json").string() + "'");
  if (r.err == "no xvfb-run") GTEST_SKIP() << "no DISPLAY and no xvfb-run";
  ASSERT_EQ(r.status, 0) << r.err;

  auto scenario = arap::loadScenario(dir / "edited.json");
  ASSERT_TRUE(scenario) << scenario.error().message;
  ASSERT_EQ(scenario->constraints.handles.size(), 1u);
  EXPECT_EQ(scenario->constraints.handles[0].vertices.size(), 2u);
  EXPECT_GT(scenario->constraints.handles[0].transform.translate.norm(), 0.05);
  EXPECT_EQ(scenario->constraints.fixed.size(), 2u * n);

  // `arap deform` by its default rule (no iteration count on either side).
  auto d = test::runCli("deform '" + (dir / "edited.json").string() + "' --backend cpu -o '" +
                        (dir / "ref.obj").string() + "'");
  ASSERT_EQ(d.status, 0) << d.err;
  auto edited = arap::readMesh(dir / "edited.obj");
  auto ref = arap::readMesh(dir / "ref.obj");
  ASSERT_TRUE(edited && ref);
  ASSERT_EQ(edited->positions.rows(), sheet.positions.rows());
  const double diag = arap::boundingBoxDiagonal(sheet.positions);
  const double rms =
      std::sqrt((edited->positions - ref->positions).rowwise().squaredNorm().mean()) / diag;
  EXPECT_LT(rms, 1e-6);
  EXPECT_LT((edited->positions - ref->positions).cwiseAbs().maxCoeff(), 1e-5 * diag);
  EXPECT_GT((edited->positions - sheet.positions).cwiseAbs().maxCoeff(), 0.05);
}

INSTANTIATE_TEST_SUITE_P(Backends, ConvergeReplay, ::testing::Values("cpu", "gpu"));

}  // namespace
