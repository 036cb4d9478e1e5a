// The window-free edit session: open, edit, undo, save, on the CPU local step.
#include <gtest/gtest.h>

#include "arap/generate.hpp"
#include "arap/mesh_io.hpp"
#include "arap/scenario.hpp"
#include "arap/test_support.hpp"
#include "engine/ui/edit_session.hpp"

namespace engine::ui {
namespace {

EditSession cpuSession() {
  return EditSession(
      [](const arap::ArapModel& model,
         const std::string& backend) -> arap::Result<std::unique_ptr<arap::LocalStep>> {
        if (backend == "gpu") return arap::makeError("no GPU here");
        return arap::makeCpuLocalStep(model);
      });
}

TEST(EditSession, OpensEditsUndoesAndSaves) {
  EditSession session = cpuSession();
  auto doc = readDocument({}, {});
  ASSERT_TRUE(doc);
  EXPECT_EQ(doc->weights, arap::WeightType::CotanClamped);  // a bare mesh's default
  ASSERT_TRUE(session.open(std::move(doc.value()), "cpu"));
  const std::size_t n = session.model().rest.vertexCount();
  const arap::Scenario bend = arap::makeBendScenario(session.model().rest);

  const EditState before = session.state();
  const arap::Positions poseBefore = session.pose();
  session.state() = fromConstraints(bend.constraints, n);
  session.commit("bend", before, poseBefore);
  session.solver().poll(true);
  const StepStats stats = session.solver().converge(1e-8);
  EXPECT_GT(stats.iterations, 0);
  EXPECT_TRUE(session.solver().converged());
  EXPECT_GT(stats.energy, 0.0);
  EXPECT_TRUE(session.undoStack().dirty());

  test::TempDir dir;
  ASSERT_TRUE(session.saveScenario(dir / "bend.json"));
  EXPECT_FALSE(session.undoStack().dirty());
  EXPECT_EQ(test::readText(dir / "bend.json").find("\"iterations\""), std::string::npos);
  auto saved = arap::loadScenario(dir / "bend.json");
  ASSERT_TRUE(saved) << saved.error().message;
  EXPECT_EQ(saved->weights, arap::WeightType::CotanClamped);
  EXPECT_EQ(saved->constraints.fixed, toConstraints(session.state(), n).fixed);
  EXPECT_TRUE(std::filesystem::exists(dir / "bend_mesh.obj"));  // the tube, for deform

  const EditCommand* undone = session.undo();
  ASSERT_NE(undone, nullptr);
  EXPECT_EQ(undone->name, "bend");
  EXPECT_TRUE(session.state() == before);
  EXPECT_LT((session.pose() - poseBefore).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NE(session.redo(), nullptr);
  EXPECT_EQ(session.undo()->name, "bend");
  EXPECT_EQ(session.undo(), nullptr);
}

TEST(EditSession, FallsBackToTheCpuAndKeepsThePoseWhenReconfigured) {
  EditSession session = cpuSession();
  auto doc = readDocument({}, {});
  ASSERT_TRUE(doc);
  doc->constraints = arap::makeBendScenario(doc->mesh).constraints;
  const auto opened = session.open(std::move(doc.value()), "gpu");
  EXPECT_FALSE(opened);  // said why, and runs on the CPU
  ASSERT_TRUE(session.loaded());
  session.solver().poll(true);
  session.solver().converge(1e-8);
  const arap::Positions pose = session.pose();
  ASSERT_TRUE(session.configure(arap::EnergyType::Spokes, arap::WeightType::Uniform, "cpu"));
  EXPECT_EQ(session.model().weightType, arap::WeightType::Uniform);
  EXPECT_EQ(session.pose(), pose);
}

TEST(EditSession, ADegenerateMeshIsAnError) {
  test::TempDir dir;
  test::writeText(dir / "flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");
  auto doc = readDocument(dir / "flat.obj", {});
  ASSERT_FALSE(doc);
  EXPECT_NE(doc.error().message.find("zero area"), std::string::npos) << doc.error().message;
}

}  // namespace
}  // namespace engine::ui
