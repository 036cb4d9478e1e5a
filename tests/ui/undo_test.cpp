// The editing state's operations and the undo stack, without a window.
#include <gtest/gtest.h>

#include "engine/ui/edit_state.hpp"

namespace engine::ui {
namespace {

arap::Positions line(int n) {
  arap::Positions p(n, 3);
  for (int i = 0; i < n; ++i) p.row(i) << i, 0, 0;
  return p;
}

TEST(EditState, RegionModesAndConstraints) {
  EditState s;
  applyRegion(s, std::vector<std::uint8_t>{0, 1, 1, 0, 0}, RegionMode::Replace);
  applyRegion(s, std::vector<std::uint8_t>{0, 0, 0, 1, 0}, RegionMode::Add);
  EXPECT_EQ(s.region, (std::vector<std::uint8_t>{0, 1, 1, 1, 0}));
  applyRegion(s, std::vector<std::uint8_t>{0, 1, 0, 0, 0}, RegionMode::Subtract);
  EXPECT_EQ(s.region, (std::vector<std::uint8_t>{0, 0, 1, 1, 0}));
  const std::vector<std::uint32_t> ids = {4};
  addToCurrentHandle(s, ids, line(5));
  const arap::Constraints c = toConstraints(s, 5);
  EXPECT_EQ(c.fixed, (std::vector<std::uint32_t>{0, 1}));  // 4 is a handle, not fixed
  ASSERT_EQ(c.handles.size(), 1u);
  EXPECT_EQ(c.handles[0].vertices, ids);
  const EditState back = fromConstraints(c, 5);
  EXPECT_EQ(back.region, (std::vector<std::uint8_t>{0, 0, 1, 1, 1}));
}

TEST(EditState, HandleGroupsMoveVerticesBetweenGroups) {
  EditState s;
  const auto rest = line(6);
  addToCurrentHandle(s, std::vector<std::uint32_t>{1, 2}, rest);
  newHandleGroup(s);
  newHandleGroup(s);  // an empty current group is reused
  EXPECT_EQ(s.handles.size(), 2u);
  addToCurrentHandle(s, std::vector<std::uint32_t>{2, 3}, rest);
  ASSERT_EQ(s.handles.size(), 2u);
  EXPECT_EQ(s.handles[0].vertices, (std::vector<std::uint32_t>{1}));
  EXPECT_EQ(s.handles[1].vertices, (std::vector<std::uint32_t>{2, 3}));
  EXPECT_DOUBLE_EQ(s.handles[1].transform.pivot.x(), 2.5);
  EXPECT_EQ(handleOf(s, 3), 1);
  EXPECT_EQ(handleOf(s, 5), -1);
  // Taking the last vertex of group 0 removes the group; the current index follows.
  addToCurrentHandle(s, std::vector<std::uint32_t>{1}, rest);
  ASSERT_EQ(s.handles.size(), 1u);
  EXPECT_EQ(s.currentHandle, 0);
}

TEST(UndoStack, UndoRedoAndBranching) {
  UndoStack stack;
  EXPECT_FALSE(stack.dirty());
  EXPECT_EQ(stack.undo(), nullptr);
  EditState a, b, c;
  b.currentHandle = 1;
  c.currentHandle = 2;
  stack.push({"first", a, b, {}, {}});
  stack.push({"second", b, c, {}, {}});
  EXPECT_TRUE(stack.dirty());
  EXPECT_EQ(stack.undoName(), "second");
  const EditCommand* u = stack.undo();
  ASSERT_NE(u, nullptr);
  EXPECT_EQ(u->before, b);
  EXPECT_TRUE(stack.canRedo());
  stack.markSaved();
  EXPECT_FALSE(stack.dirty());
  stack.push({"third", b, a, {}, {}});  // drops "second"
  EXPECT_FALSE(stack.canRedo());
  EXPECT_EQ(stack.size(), 2u);
  EXPECT_TRUE(stack.dirty());
  EXPECT_EQ(stack.undo()->name, "third");
  EXPECT_FALSE(stack.dirty());
  EXPECT_EQ(stack.redo()->name, "third");
  EXPECT_EQ(stack.redo(), nullptr);
}

}  // namespace
}  // namespace engine::ui
