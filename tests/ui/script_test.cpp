// Replay script parsing and writing.
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include "engine/ui/keys.hpp"

#include "engine/ui/script.hpp"

namespace engine::ui {
namespace {

constexpr const char* kScript = R"({"window":[320,200],"events":[
  {"frame":3,"type":"mouse_move","x":200,"y":150},
  {"frame":2,"type":"key","key":"R","action":"press"},
  {"frame":3,"type":"mouse_button","button":"left","action":"press","mods":["shift"]},
  {"frame":9,"type":"key","key":"LEFT_CONTROL","action":"release"},
  {"frame":10,"type":"scroll","dy":-2},
  {"frame":20,"type":"screenshot","path":"shot.png"},
  {"frame":21,"type":"converge","iterations":50,"tolerance":1e-6},
  {"frame":23,"type":"quit"}]})";

TEST(Script, ParsesSortsAndRoundTrips) {
  auto script = parseScript(kScript, "s.json");
  ASSERT_TRUE(script) << script.error().message;
  EXPECT_EQ(script->width, 320u);
  EXPECT_EQ(script->height, 200u);
  ASSERT_EQ(script->events.size(), 8u);
  EXPECT_EQ(script->events[0].type, EventType::Key);  // frame 2 first, stable otherwise
  EXPECT_EQ(script->events[0].key, kKeyR);
  EXPECT_EQ(script->events[1].type, EventType::MouseMove);
  EXPECT_EQ(script->events[2].button, kMouseLeft);
  EXPECT_EQ(script->events[2].mods, kModShift);
  EXPECT_EQ(script->events[3].key, kKeyLeftControl);
  EXPECT_EQ(script->events[3].action, kRelease);
  EXPECT_EQ(script->events[4].y, -2);
  EXPECT_EQ(script->events[5].path, "shot.png");
  EXPECT_EQ(script->events[6].iterations, 50);

  auto again = parseScript(toJson(*script), "again");
  ASSERT_TRUE(again) << again.error().message;
  ASSERT_EQ(again->events.size(), script->events.size());
  for (std::size_t i = 0; i < again->events.size(); ++i) {
    EXPECT_EQ(again->events[i].type, script->events[i].type);
    EXPECT_EQ(again->events[i].key, script->events[i].key);
    EXPECT_EQ(again->events[i].mods, script->events[i].mods);
    EXPECT_EQ(again->events[i].x, script->events[i].x);
    EXPECT_EQ(again->events[i].y, script->events[i].y);
  }
}

TEST(Script, RejectsBadEventsWithTheirIndex) {
  auto bad = parseScript(R"({"events":[{"frame":0,"type":"quit"},{"frame":1,"type":"key",
      "key":"NOPE","action":"press"}]})",
                         "bad.json");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("bad.json: events[1]: unknown key"), std::string::npos)
      << bad.error().message;
  EXPECT_FALSE(parseScript("[1,2]", "x"));
  EXPECT_FALSE(parseScript(R"({"events":[{"frame":-1,"type":"quit"}]})", "x"));
  EXPECT_FALSE(parseScript(R"({"events":[{"frame":0,"type":"save_mesh"}]})", "x"));
  // An iteration count beyond an int is refused, not converted (a fuzzer's 1e110).
  auto huge = parseScript(R"({"events":[{"frame":0,"type":"converge","iterations":1e110}]})", "x");
  ASSERT_FALSE(huge);
  EXPECT_NE(huge.error().message.find("\"iterations\" must be from 1 to 1e9"), std::string::npos)
      << huge.error().message;
  EXPECT_TRUE(parseScript(R"({"events":[{"frame":0,"type":"converge","iterations":1e9}]})", "x"));
}

TEST(Script, WidgetTextAndDropEvents) {
  auto script = parseScript(R"({"events":[
      {"frame":1,"type":"mouse_move","widget":"Save mesh"},
      {"frame":2,"type":"text","text":"out.obj"},
      {"frame":3,"type":"drop","path":"/tmp/a.obj"},
      {"frame":4,"type":"key","key":"F1","action":"press"}]})",
                            "w.json");
  ASSERT_TRUE(script) << script.error().message;
  ASSERT_EQ(script->events.size(), 4u);
  EXPECT_EQ(script->events[0].widget, "Save mesh");
  EXPECT_EQ(script->events[1].type, EventType::Text);
  EXPECT_EQ(script->events[1].text, "out.obj");
  EXPECT_EQ(script->events[2].type, EventType::Drop);
  EXPECT_EQ(script->events[2].path, "/tmp/a.obj");
  EXPECT_EQ(script->events[3].key, kKeyF1);
  auto again = parseScript(toJson(*script), "again");
  ASSERT_TRUE(again) << again.error().message;
  EXPECT_EQ(again->events[0].widget, "Save mesh");
  EXPECT_EQ(again->events[1].text, "out.obj");
  EXPECT_EQ(again->events[2].path, "/tmp/a.obj");
  EXPECT_FALSE(parseScript(R"({"events":[{"frame":0,"type":"drop"}]})", "x"));
  EXPECT_FALSE(parseScript(R"({"events":[{"frame":0,"type":"text"}]})", "x"));
  EXPECT_FALSE(parseScript(R"({"events":[{"frame":0,"type":"mouse_move","widget":""}]})", "x"));
}

TEST(Script, KeyNames) {
  EXPECT_EQ(keyFromName("ENTER"), kKeyEnter);
  EXPECT_EQ(keyFromName("F"), kKeyF);
  EXPECT_EQ(keyFromName("F5"), kKeyF5);
  EXPECT_EQ(keyFromName("7"), kKey7);
  EXPECT_FALSE(keyFromName("F13"));
  EXPECT_EQ(keyName(kKeyLeftShift), "LEFT_SHIFT");
  EXPECT_EQ(keyName(kKeyZ), "Z");
}

TEST(Script, BadValuesAreShownShortly) {
  // A key name of 100 kB and a nested action are named briefly, not echoed.
  const std::string huge(100000, 'K');
  auto bad = parseScript(
      R"({"events":[{"frame":0,"type":"key","key":")" + huge + R"(","action":"press"}]})",
      "huge.json");
  ASSERT_FALSE(bad);
  EXPECT_LT(bad.error().message.size(), 200u) << bad.error().message.substr(0, 300);
  EXPECT_NE(bad.error().message.find("unknown key \"KKKK"), std::string::npos);
  bad =
      parseScript(R"({"events":[{"frame":0,"type":"key","key":"R","action":[[[1]]]}]})", "a.json");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("\"action\" missing"), std::string::npos);
  bad = parseScript(R"({"events":[{"frame":0,"type":"key","key":"R","mods":[{"a":[1,2]}],
      "action":"press"}]})",
                    "m.json");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("unknown mod a value of type object"), std::string::npos)
      << bad.error().message;
  // An unknown type with a newline and a terminal escape in it: quoted and escaped, one line
  // (a fuzzer's find).
  bad = parseScript(R"({"events":[{"frame":1,"type":"k\n\u001b[2J"}]})", "t.json");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().message.find('\n'), std::string::npos) << bad.error().message;
  EXPECT_EQ(bad.error().message.find('\x1b'), std::string::npos) << bad.error().message;
  EXPECT_NE(bad.error().message.find(R"(unknown type "k\n)"), std::string::npos)
      << bad.error().message;
  bad = parseScript(R"({"events":[{"frame":0,"type":")" + huge + R"("}]})", "long.json");
  ASSERT_FALSE(bad);
  EXPECT_LT(bad.error().message.size(), 200u);
}

TEST(Script, AFifoOrFolderIsRefusedWithoutBlocking) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("arap-script-test-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto fifo = dir / "script.json";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  auto r = loadScript(fifo);  // nothing writes to it: opening it for reading would block
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("not a regular file"), std::string::npos) << r.error().message;
  r = loadScript(dir);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("not a regular file"), std::string::npos) << r.error().message;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace engine::ui
