// Crash recovery without a window: which autosave is left behind (locks, running processes,
// PIDs handed on), which one is offered, and what restore, discard and a clean exit remove.
#include "engine/ui/recovery.hpp"

#include <cstdlib>
#include <filesystem>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "arap/generate.hpp"
#include "arap/mesh_io.hpp"
#include "arap/scenario.hpp"
#include "arap/test_support.hpp"

namespace {

namespace fs = std::filesystem;
using engine::ui::ProcessId;
using engine::ui::Recovery;

/// A process that has ended and been reaped: its PID names nothing (until the system hands it
/// to a new process, which a test cannot rule out but will not meet in its few milliseconds).
ProcessId endedProcess() {
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  int status = 0;
  ::waitpid(child, &status, 0);
  return {long(child), 1};
}

/// A scenario as the editor autosaves the built-in tube: the mesh in STEM_mesh.obj beside it.
void writeTubeAutosave(const fs::path& path) {
  const arap::Mesh tube = arap::makeTube();
  const std::string meshName = path.stem().string() + "_mesh.obj";
  ASSERT_TRUE(arap::writeMesh(path.parent_path() / meshName, tube));
  arap::Scenario s;
  s.name = path.stem().string();
  s.mesh = meshName;
  s.weights = arap::WeightType::CotanClamped;
  arap::HandleGroup h;
  for (Eigen::Index v = 0; v < tube.positions.rows(); ++v)
    if (tube.positions(v, 0) > 0.999) h.vertices.push_back(std::uint32_t(v));
  h.transform.translate = {0, 0.3, 0};
  s.constraints.handles.push_back(h);
  s.constraints.fixed = {0, 1, 2};
  test::writeText(path, arap::toJson(s));
}

/// Points the temporary folder (and so the default autosave folder) at `dir` while alive.
class TempFolder {
 public:
  explicit TempFolder(const fs::path& dir) {
    if (const char* old = std::getenv("TMPDIR")) old_ = old;
    ::setenv("TMPDIR", dir.c_str(), 1);
  }
  ~TempFolder() {
    if (old_.empty())
      ::unsetenv("TMPDIR");
    else
      ::setenv("TMPDIR", old_.c_str(), 1);
  }

 private:
  std::string old_;
};

TEST(Recovery, RunningProcessesAreTheLiveOnes) {
  const ProcessId self = engine::ui::currentProcess();
  EXPECT_EQ(self.pid, long(::getpid()));
  EXPECT_NE(self.start, 0u);  // Linux: /proc/self/stat
  EXPECT_TRUE(engine::ui::isRunning(self));
  EXPECT_TRUE(engine::ui::isRunning({self.pid, 0}));  // start unknown: the PID decides
  // The same PID with another start time is a program that was given it later.
  EXPECT_FALSE(engine::ui::isRunning({self.pid, self.start + 1}));
  EXPECT_FALSE(engine::ui::isRunning(endedProcess()));
  EXPECT_FALSE(engine::ui::isRunning({0, 0}));
  EXPECT_FALSE(engine::ui::isRunning({-1, 0}));
}

TEST(Recovery, LeftBehindUnlessARunningProcessHoldsIt) {
  test::TempDir dir;
  const fs::path autosave = dir / "autosave-1.json";
  const fs::path lock = engine::ui::lockPath(autosave);
  EXPECT_EQ(lock.filename(), "autosave-1.json.lock");
  EXPECT_FALSE(engine::ui::isLeftBehind(autosave));  // nothing there
  writeTubeAutosave(autosave);
  EXPECT_TRUE(engine::ui::isLeftBehind(autosave));  // no lock: no editor holds it

  const ProcessId self = engine::ui::currentProcess();
  ASSERT_TRUE(engine::ui::writeLock(lock, self));
  ASSERT_TRUE(engine::ui::readLock(lock));
  EXPECT_EQ(*engine::ui::readLock(lock), self);
  EXPECT_FALSE(engine::ui::isLeftBehind(autosave));

  ASSERT_TRUE(engine::ui::writeLock(lock, endedProcess()));
  EXPECT_TRUE(engine::ui::isLeftBehind(autosave));
  ASSERT_TRUE(engine::ui::writeLock(lock, {self.pid, self.start + 1}));  // PID handed on
  EXPECT_TRUE(engine::ui::isLeftBehind(autosave));
  test::writeText(lock, "not a lock\n");
  EXPECT_FALSE(engine::ui::readLock(lock));
  EXPECT_TRUE(engine::ui::isLeftBehind(autosave));
}

TEST(Recovery, OffersTheNewestLeftBehind) {
  test::TempDir dir;
  const fs::path older = dir / "autosave-1.json", newer = dir / "autosave-2.json",
                 held = dir / "autosave-3.json";
  for (const auto& p : {older, newer, held}) writeTubeAutosave(p);
  const auto now = fs::last_write_time(older);
  fs::last_write_time(older, now - std::chrono::hours(2));
  fs::last_write_time(newer, now - std::chrono::hours(1));
  ASSERT_TRUE(engine::ui::writeLock(engine::ui::lockPath(held), engine::ui::currentProcess()));
  ASSERT_TRUE(engine::ui::writeLock(engine::ui::lockPath(newer), endedProcess()));

  auto all = engine::ui::autosavesIn(dir.path());
  EXPECT_EQ(all.size(), 3u);
  auto left = engine::ui::findLeftAutosave(all);
  ASSERT_TRUE(left);
  EXPECT_EQ(left->path, newer);
  EXPECT_EQ(left->mesh, "the built-in tube");
  const std::string text = left->describe();
  EXPECT_EQ(text.rfind("the built-in tube, 20", 0), 0u) << text;  // then the date and time

  // A scenario of a mesh file is named by the file.
  auto s = arap::loadScenario(older);
  ASSERT_TRUE(s);
  s->mesh = "meshes/bunny.obj";
  test::writeText(older, arap::toJson(*s));
  const std::vector<fs::path> one = {older};
  EXPECT_EQ(engine::ui::findLeftAutosave(one)->mesh, "bunny.obj");
  EXPECT_FALSE(engine::ui::findLeftAutosave(std::vector<fs::path>{held}));
}

TEST(Recovery, LoadsTheTubeBackAsTheTube) {
  test::TempDir dir;
  const fs::path autosave = dir / "autosave-7.json";
  writeTubeAutosave(autosave);
  auto doc = engine::ui::loadAutosave(autosave);
  ASSERT_TRUE(doc) << doc.error().message;
  EXPECT_EQ(doc->meshPath, "tube.obj");  // not the file about to be removed
  EXPECT_EQ(doc->mesh.positions, arap::makeTube().positions);
  ASSERT_TRUE(doc->constraints);
  ASSERT_EQ(doc->constraints->handles.size(), 1u);
  EXPECT_EQ(doc->constraints->handles[0].transform.translate.y(), 0.3);
  EXPECT_EQ(doc->weights, arap::WeightType::CotanClamped);

  test::writeText(dir / "broken.json", "{\"mesh\": ");
  auto broken = engine::ui::loadAutosave(dir / "broken.json");
  ASSERT_FALSE(broken);
  EXPECT_NE(broken.error().message.find("broken.json"), std::string::npos)
      << broken.error().message;
}

TEST(Recovery, RemoveTakesTheTubeMeshOnlyWhenNamed) {
  test::TempDir dir;
  const fs::path autosave = dir / "autosave-5.json";
  writeTubeAutosave(autosave);
  ASSERT_TRUE(engine::ui::writeLock(engine::ui::lockPath(autosave), endedProcess()));
  test::writeText(dir / "other_mesh.obj", "v 0 0 0\n");
  ASSERT_TRUE(engine::ui::removeAutosave(autosave));
  EXPECT_FALSE(fs::exists(autosave));
  EXPECT_FALSE(fs::exists(dir / "autosave-5_mesh.obj"));
  EXPECT_FALSE(fs::exists(engine::ui::lockPath(autosave)));
  EXPECT_TRUE(fs::exists(dir / "other_mesh.obj"));

  // A scenario of another mesh keeps a file that happens to have the tube's name; a lock a
  // running process holds stays.
  writeTubeAutosave(autosave);
  auto s = arap::loadScenario(autosave);
  ASSERT_TRUE(s);
  s->mesh = "bunny.obj";
  test::writeText(autosave, arap::toJson(*s));
  ASSERT_TRUE(engine::ui::writeLock(engine::ui::lockPath(autosave), engine::ui::currentProcess()));
  ASSERT_TRUE(engine::ui::removeAutosave(autosave));
  EXPECT_FALSE(fs::exists(autosave));
  EXPECT_TRUE(fs::exists(dir / "autosave-5_mesh.obj"));
  EXPECT_TRUE(fs::exists(engine::ui::lockPath(autosave)));
}

TEST(Recovery, NamedFileOfACrashedRunWaitsForAChoice) {
  test::TempDir dir;
  const fs::path autosave = dir / "edit.json";
  writeTubeAutosave(autosave);
  const std::string before = test::readText(autosave);
  ASSERT_TRUE(engine::ui::writeLock(engine::ui::lockPath(autosave), endedProcess()));

  {
    Recovery r = Recovery::start(autosave);
    EXPECT_EQ(r.path(), autosave);
    EXPECT_TRUE(r.problem().empty()) << r.problem();
    ASSERT_TRUE(r.offer());
    EXPECT_EQ(r.offer()->path, autosave);
    EXPECT_FALSE(r.canWrite());  // the offer is its own file: not overwritten before a choice
    EXPECT_EQ(*engine::ui::readLock(engine::ui::lockPath(autosave)), engine::ui::currentProcess());
    // A second editor on the same file while this one runs: no autosave, and no offer.
    Recovery second = Recovery::start(autosave);
    EXPECT_TRUE(second.path().empty());
    EXPECT_FALSE(second.offer());
    EXPECT_NE(second.problem().find("running editor"), std::string::npos) << second.problem();
    // Quit without choosing: the autosave stays as it was, without a lock.
    r.finish();
  }
  EXPECT_EQ(test::readText(autosave), before);
  EXPECT_FALSE(fs::exists(engine::ui::lockPath(autosave)));

  {
    Recovery r = Recovery::start(autosave);
    ASSERT_TRUE(r.offer());  // a lock-less autosave is left behind too
    ASSERT_TRUE(r.discard());
    EXPECT_FALSE(r.offer());
    EXPECT_FALSE(fs::exists(autosave));
    EXPECT_FALSE(fs::exists(dir / "edit_mesh.obj"));
    EXPECT_TRUE(r.canWrite());
    test::writeText(autosave, "{}");  // what the editor then autosaves
    r.finish();
  }
  EXPECT_FALSE(fs::exists(autosave));
  EXPECT_FALSE(fs::exists(engine::ui::lockPath(autosave)));
}

TEST(Recovery, DefaultFolderOffersOtherEditorsLeftovers) {
  test::TempDir tmp;
  TempFolder folder(tmp.path());
  auto dir = engine::ui::defaultAutosaveDir();
  ASSERT_TRUE(dir) << dir.error().message;
  EXPECT_EQ(dir->parent_path(), tmp.path());
  const fs::path crashed = *dir / "autosave-91.json";
  writeTubeAutosave(crashed);
  ASSERT_TRUE(engine::ui::writeLock(engine::ui::lockPath(crashed), endedProcess()));
  // Another editor running at once (the parent process stands in for it).
  const fs::path running = *dir / "autosave-92.json";
  writeTubeAutosave(running);
  ASSERT_TRUE(engine::ui::writeLock(engine::ui::lockPath(running), {long(::getppid()), 0}));
  // An editor that crashed before it had anything to save.
  const fs::path staleLock = *dir / "autosave-93.json.lock";
  ASSERT_TRUE(engine::ui::writeLock(staleLock, endedProcess()));

  Recovery r = Recovery::start({});
  EXPECT_EQ(r.path(), *dir / ("autosave-" + std::to_string(::getpid()) + ".json"));
  EXPECT_FALSE(fs::exists(staleLock));
  ASSERT_TRUE(r.offer());
  EXPECT_EQ(r.offer()->path, crashed);
  EXPECT_TRUE(r.canWrite());

  // Restore: the edit goes to this editor's own autosave first, then the crashed run's files.
  auto failed = r.restored(
      [](const fs::path&) -> arap::Result<void> { return arap::makeError("disk full"); });
  EXPECT_FALSE(failed);
  EXPECT_TRUE(fs::exists(crashed));  // not saved elsewhere: kept
  Recovery again = Recovery::start({});
  ASSERT_TRUE(again.offer());
  EXPECT_EQ(again.offer()->path, crashed);
  ASSERT_TRUE(again.restored([](const fs::path& own) -> arap::Result<void> {
    test::writeText(own, "{}");
    return {};
  }));
  EXPECT_FALSE(fs::exists(crashed));
  EXPECT_FALSE(fs::exists(*dir / "autosave-91_mesh.obj"));
  EXPECT_FALSE(fs::exists(engine::ui::lockPath(crashed)));
  EXPECT_TRUE(fs::exists(running));  // the running editor's is never touched
  again.finish();
  r.finish();
  EXPECT_FALSE(fs::exists(again.path()));
  EXPECT_FALSE(fs::exists(engine::ui::lockPath(again.path())));
  EXPECT_TRUE(fs::exists(engine::ui::lockPath(running)));
}

TEST(Recovery, UnusableDefaultFolderTurnsAutosaveOff) {
  test::TempDir tmp;
  TempFolder folder(tmp.path());
  test::writeText(tmp / ("arap-edit-" + std::to_string(::getuid())), "a file, not a folder");
  auto dir = engine::ui::defaultAutosaveDir();
  ASSERT_FALSE(dir);
  EXPECT_NE(dir.error().message.find("not a folder"), std::string::npos) << dir.error().message;
  Recovery r = Recovery::start({});
  EXPECT_TRUE(r.path().empty());
  EXPECT_FALSE(r.canWrite());
  EXPECT_NE(r.problem().find("autosave is off"), std::string::npos) << r.problem();
  r.finish();
}

}  // namespace
