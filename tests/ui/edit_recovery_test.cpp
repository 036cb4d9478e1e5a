// `arap edit --autosave FILE` after a crash: FILE and its lock as a run that ended unexpectedly
// leaves them, then a replay that presses the recovery modal's Restore or Discard.
#include <filesystem>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "arap/generate.hpp"
#include "arap/mesh_io.hpp"
#include "arap/scenario.hpp"
#include "arap/test_support.hpp"
#include "engine/ui/recovery.hpp"
#include "ui/editor_support.hpp"

namespace {

namespace fs = std::filesystem;
using test::runEditor;
using test::ScriptBuilder;

constexpr int kWidth = 640, kHeight = 400;  // the modal's line fits

/// What an editor of the built-in tube leaves when it is killed: its autosave (a scenario with
/// the tube beside it, as EditSession::saveScenario writes it) and its lock, naming a process
/// that is gone.
arap::Scenario leaveCrashedAutosave(const fs::path& autosave) {
  const arap::Mesh tube = arap::makeTube();
  const std::string meshName = autosave.stem().string() + "_mesh.obj";
  EXPECT_TRUE(arap::writeMesh(autosave.parent_path() / meshName, tube));
  arap::Scenario s;
  s.name = autosave.stem().string();
  s.mesh = meshName;
  s.weights = arap::WeightType::CotanClamped;  // the editor's for a bare mesh
  arap::HandleGroup h;
  for (Eigen::Index v = 0; v < tube.positions.rows(); ++v) {
    if (tube.positions(v, 0) > 0.999) h.vertices.push_back(std::uint32_t(v));
    if (tube.positions(v, 0) < -0.5) s.constraints.fixed.push_back(std::uint32_t(v));
  }
  h.transform.translate = {0, 0.3, 0.05};
  h.transform.pivot = {1, 0, 0};
  s.constraints.handles.push_back(h);
  test::writeText(autosave, arap::toJson(s));
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  int status = 0;
  ::waitpid(child, &status, 0);
  EXPECT_TRUE(engine::ui::writeLock(engine::ui::lockPath(autosave), {long(child), 1}));
  return s;
}

std::string autosaveArgs(const test::TempDir& dir) {
  return "--replay '" + (dir / "script.json").string() + "' --autosave '" +
         (dir / "crash.json").string() + "'";
}

TEST(EditRecovery, RestoreBringsBackTheEditAsAnUndoableStep) {
  test::TempDir dir;
  const arap::Scenario left = leaveCrashedAutosave(dir / "crash.json");
  ScriptBuilder s;
  s.frame = 3;  // the modal shows from the second frame
  s.clickWidget("Restore");
  s.events.push_back({{"frame", s.frame}, {"type", "converge"}, {"iterations", 2000}});
  s.file("save_scenario", dir / "restored.json");
  s.file("save_mesh", dir / "restored.obj");
  ++s.frame;
  s.key("Z", "press", {"control"});
  s.key("Z", "release", {"control"});
  ++s.frame;
  s.file("save_scenario", dir / "undone.json");
  ++s.frame;
  s.quit();
  test::writeText(dir / "script.json", s.json(kWidth, kHeight));

  auto r = runEditor(autosaveArgs(dir));
  if (r.err == "no xvfb-run") GTEST_SKIP() << "no DISPLAY and no xvfb-run";
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("restored the edit of the built-in tube"), std::string::npos) << r.err;

  auto restored = arap::loadScenario(dir / "restored.json");
  ASSERT_TRUE(restored) << restored.error().message;
  ASSERT_EQ(restored->constraints.handles.size(), 1u);
  const auto& handle = restored->constraints.handles[0];
  EXPECT_EQ(handle.vertices, left.constraints.handles[0].vertices);
  EXPECT_EQ(handle.transform.translate, left.constraints.handles[0].transform.translate);
  EXPECT_EQ(restored->constraints.fixed, left.constraints.fixed);
  // The pose solves for it: the handle on its target, the fixed vertices at rest.
  const arap::Mesh tube = arap::makeTube();
  auto mesh = arap::readMesh(dir / "restored.obj");
  ASSERT_TRUE(mesh) << mesh.error().message;
  for (auto v : handle.vertices) {
    const Eigen::Vector3d target = handle.transform.apply(tube.positions.row(v).transpose());
    EXPECT_LT((mesh->positions.row(v).transpose() - target).norm(), 1e-9) << v;
  }
  for (auto v : left.constraints.fixed) EXPECT_EQ(mesh->positions.row(v), tube.positions.row(v));
  // Ctrl+Z takes the restore back.
  auto undone = arap::loadScenario(dir / "undone.json");
  ASSERT_TRUE(undone) << undone.error().message;
  EXPECT_TRUE(undone->constraints.handles.empty());
  EXPECT_TRUE(undone->constraints.fixed.empty());
  // A clean exit leaves nothing to recover.
  EXPECT_FALSE(fs::exists(dir / "crash.json"));
  EXPECT_FALSE(fs::exists(dir / "crash_mesh.obj"));
  EXPECT_FALSE(fs::exists(dir / "crash.json.lock"));
}

TEST(EditRecovery, RestoreOpensTheAutosavesMeshWhenAnotherIsOpen) {
  test::TempDir dir;
  const arap::Scenario left = leaveCrashedAutosave(dir / "crash.json");
  ASSERT_TRUE(arap::writeMesh(dir / "small.obj", arap::makeTube(8, 6)));
  ScriptBuilder s;
  s.frame = 3;
  s.clickWidget("Restore");
  s.file("save_scenario", dir / "restored.json");
  ++s.frame;
  s.key("Z", "press", {"control"});
  s.key("Z", "release", {"control"});
  ++s.frame;
  s.file("save_scenario", dir / "undone.json");
  s.file("save_mesh", dir / "undone.obj");
  ++s.frame;
  s.quit();
  test::writeText(dir / "script.json", s.json(kWidth, kHeight));

  // Built by appending: GCC 12 warns (-Wrestrict, falsely) on "'" + std::string&&.
  std::string args = autosaveArgs(dir);
  args += " '";
  args += (dir / "small.obj").string();
  args += "'";
  auto r = runEditor(args);
  if (r.err == "no xvfb-run") GTEST_SKIP() << "no DISPLAY and no xvfb-run";
  ASSERT_EQ(r.status, 0) << r.err;
  auto restored = arap::loadScenario(dir / "restored.json");
  ASSERT_TRUE(restored) << restored.error().message;
  ASSERT_EQ(restored->constraints.handles.size(), 1u);
  EXPECT_EQ(restored->constraints.handles[0].vertices, left.constraints.handles[0].vertices);
  // The tube again, saved beside the new scenario: nothing points at the removed autosave.
  EXPECT_EQ(restored->mesh, "restored_mesh.obj");
  auto mesh = arap::readMesh(dir / "restored_mesh.obj");
  ASSERT_TRUE(mesh) << mesh.error().message;
  EXPECT_EQ(mesh->positions, arap::makeTube().positions);
  // Undo takes the edit back and leaves the autosave's mesh open.
  auto undone = arap::loadScenario(dir / "undone.json");
  ASSERT_TRUE(undone) << undone.error().message;
  EXPECT_TRUE(undone->constraints.handles.empty());
  auto undoneMesh = arap::readMesh(dir / "undone.obj");
  ASSERT_TRUE(undoneMesh);
  EXPECT_EQ(undoneMesh->positions.rows(), arap::makeTube().positions.rows());
  EXPECT_FALSE(fs::exists(dir / "crash.json"));
  EXPECT_FALSE(fs::exists(dir / "crash_mesh.obj"));
}

TEST(EditRecovery, DiscardRemovesTheAutosaveOnlyOnceChosen) {
  test::TempDir dir;
  leaveCrashedAutosave(dir / "crash.json");
  const std::string saved = test::readText(dir / "crash.json");
  // Quit with the modal still open: nothing chosen, nothing removed.
  {
    ScriptBuilder s;
    s.frame = 4;
    s.quit();
    test::writeText(dir / "script.json", s.json(kWidth, kHeight));
    auto r = runEditor(autosaveArgs(dir));
    if (r.err == "no xvfb-run") GTEST_SKIP() << "no DISPLAY and no xvfb-run";
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(test::readText(dir / "crash.json"), saved);
    EXPECT_TRUE(fs::exists(dir / "crash_mesh.obj"));
  }
  ScriptBuilder s;
  s.frame = 3;
  s.clickWidget("Discard");
  s.file("save_scenario", dir / "after.json");
  ++s.frame;
  s.quit();
  test::writeText(dir / "script.json", s.json(kWidth, kHeight));
  auto r = runEditor(autosaveArgs(dir));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_FALSE(fs::exists(dir / "crash.json"));
  EXPECT_FALSE(fs::exists(dir / "crash_mesh.obj"));
  EXPECT_FALSE(fs::exists(dir / "crash.json.lock"));
  auto after = arap::loadScenario(dir / "after.json");
  ASSERT_TRUE(after) << after.error().message;
  EXPECT_TRUE(after->constraints.handles.empty());
}

TEST(EditRecovery, ReplayWithoutAutosaveIsNotOffered) {
  // A left-behind autosave in the default folder: a replay that names none never sees it.
  test::TempDir tmp;
  const fs::path folder = tmp / ("arap-edit-" + std::to_string(::getuid()));
  fs::create_directory(folder);
  fs::permissions(folder, fs::perms::owner_all);
  leaveCrashedAutosave(folder / "autosave-1.json");
  ScriptBuilder s;
  s.frame = 3;
  s.clickWidget("Restore");
  s.quit();
  test::writeText(tmp / "script.json", s.json(kWidth, kHeight));
  const char* old = std::getenv("TMPDIR");
  const std::string saved = old ? old : "";
  ::setenv("TMPDIR", tmp.path().c_str(), 1);
  auto r = runEditor("--replay '" + (tmp / "script.json").string() + "'");
  if (saved.empty())
    ::unsetenv("TMPDIR");
  else
    ::setenv("TMPDIR", saved.c_str(), 1);
  if (r.err == "no xvfb-run") GTEST_SKIP() << "no DISPLAY and no xvfb-run";
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("no widget \"Restore\""), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(folder / "autosave-1.json"));
}

TEST(EditRecovery, AutosaveMustBeAScenarioName) {
  auto r = test::runCli("edit --autosave edit.obj");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--autosave must name a .json file"), std::string::npos) << r.err;
}

}  // namespace
