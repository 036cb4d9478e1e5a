// The toolbox's sections against a column of simulated heights: what fits the window stays
// open, the section opened last is never closed for room, and what was closed for room comes
// back when the window grows.
#include <array>

#include <gtest/gtest.h>

#include "engine/ui/toolbox_sections.hpp"

namespace engine::ui {
namespace {

constexpr float kTop = 40;     // the title bar and the first line
constexpr float kHeader = 20;  // one section's header
constexpr std::array<float, kSectionCount> kBodies{200, 150, 180, 120, 200};

float heightOf(const ToolboxSections& s, std::array<float, kSectionCount>& bodies) {
  float h = kTop + kSectionCount * kHeader;
  for (int i = 0; i < kSectionCount; ++i) {
    const bool open = s.open(Section(i));
    bodies[std::size_t(i)] = open ? kBodies[std::size_t(i)] : 0;
    h += bodies[std::size_t(i)];
  }
  return h;
}

/// Frames until nothing changes (one closes what is too much, then one per section coming
/// back at most); the height of the last.
float settle(ToolboxSections& s, float available) {
  std::array<float, kSectionCount> bodies{};
  for (int frame = 0; frame < 2 * kSectionCount + 1; ++frame) {
    const float h = heightOf(s, bodies);
    if (!s.fit(h, available, bodies)) return h;
  }
  ADD_FAILURE() << "the sections never settled at " << available << " px";
  return 0;
}

int openCount(const ToolboxSections& s) {
  int n = 0;
  for (int i = 0; i < kSectionCount; ++i) n += s.open(Section(i));
  return n;
}

TEST(ToolboxSections, AllOpenWhereTheyFitAndTheLowestCloseFirstWhereNot) {
  // One frame settles a window too short: the next changes nothing.
  ToolboxSections once;
  std::array<float, kSectionCount> bodies{};
  EXPECT_TRUE(once.fit(heightOf(once, bodies), 700, bodies));
  const float h = heightOf(once, bodies);
  EXPECT_LE(h, 700);
  EXPECT_FALSE(once.fit(h, 700, bodies));

  ToolboxSections tall;
  EXPECT_FLOAT_EQ(settle(tall, 1200), kTop + 5 * kHeader + 850);
  EXPECT_EQ(openCount(tall), kSectionCount);

  ToolboxSections small;
  EXPECT_LE(settle(small, 700), 700);
  // Files and View went (990 - 200 - 120 = 670 px); Solver, Handles and Tools stay.
  EXPECT_TRUE(small.open(Section::Solver));
  EXPECT_TRUE(small.open(Section::Handles));
  EXPECT_TRUE(small.open(Section::Tools));
  EXPECT_FALSE(small.open(Section::View));
  EXPECT_FALSE(small.open(Section::Files));
}

TEST(ToolboxSections, EverySectionOpenedByHandFitsAndStaysOpen) {
  // Each section fits on its own beside the headers from 340 px.
  for (float available : {360.0f, 450.0f, 600.0f}) {
    ToolboxSections s;
    settle(s, available);
    for (int i = kSectionCount - 1; i >= 0; --i) {
      s.setOpen(Section(i), true);
      const float h = settle(s, available);
      EXPECT_LE(h, available) << "section " << i << " at " << available << " px";
      EXPECT_TRUE(s.open(Section(i))) << "section " << i << " at " << available << " px";
    }
  }
}

TEST(ToolboxSections, ASectionTallerThanTheWindowScrollsRatherThanClosing) {
  ToolboxSections s;
  EXPECT_LE(settle(s, 200), 200);  // every header, no section
  EXPECT_EQ(openCount(s), 0);
  s.setOpen(Section::Solver, true);
  EXPECT_GT(settle(s, 200), 200);
  EXPECT_TRUE(s.open(Section::Solver));
}

TEST(ToolboxSections, ClosedForRoomComesBackWhenTheWindowGrowsButClosedByHandDoesNot) {
  ToolboxSections s;
  settle(s, 700);
  ASSERT_FALSE(s.open(Section::Files));
  ASSERT_TRUE(s.open(Section::Tools));
  s.setOpen(Section::Tools, false);  // by hand
  settle(s, 700);
  EXPECT_TRUE(s.open(Section::View));  // Tools' room let one closed for room back
  settle(s, 1200);
  EXPECT_TRUE(s.open(Section::Files));
  EXPECT_FALSE(s.open(Section::Tools));
  EXPECT_EQ(openCount(s), kSectionCount - 1);
}

}  // namespace
}  // namespace engine::ui
