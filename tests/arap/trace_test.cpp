// The trace recorder: off by default, nested spans, one track per thread, named tracks with
// explicit times, and a Chrome trace-event file that parses.
#include <fstream>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "arap/test_support.hpp"
#include "arap/trace.hpp"

namespace {

namespace trace = arap::trace;
using nlohmann::json;

std::vector<json> spans(const json& doc, const std::string& name = {}) {
  std::vector<json> out;
  for (const auto& e : doc.at("traceEvents"))
    if (e.at("ph") == "X" && (name.empty() || e.at("name") == name)) out.push_back(e);
  return out;
}

/// The name given to `tid` by a thread_name metadata event, or "".
std::string trackName(const json& doc, int tid) {
  for (const auto& e : doc.at("traceEvents"))
    if (e.at("ph") == "M" && e.at("name") == "thread_name" && e.at("tid") == tid)
      return e.at("args").at("name");
  return {};
}

TEST(Trace, OffByDefaultRecordsNothing) {
  ASSERT_FALSE(trace::enabled());
  { trace::Scope scope("ignored", "test"); }
  trace::complete(trace::track("gpu"), "ignored", "test", 0, 1);
  EXPECT_EQ(trace::track("gpu"), -1);
  test::TempDir dir;
  ASSERT_TRUE(trace::finish(dir.path() / "t.json"));
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "t.json"));
  EXPECT_TRUE(spans(json::parse(trace::toJson())).empty());
}

TEST(Trace, SpansNestAndCarryTheFields) {
  trace::start();
  {
    trace::Scope outer("outer", "test");
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    {
      trace::Scope inner(std::string("inner"), "test");  // a temporary name is copied
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }
  const json doc = json::parse(trace::toJson());
  trace::stop();
  const auto outer = spans(doc, "outer");
  const auto inner = spans(doc, "inner");
  ASSERT_EQ(outer.size(), 1u);
  ASSERT_EQ(inner.size(), 1u);
  for (const auto& e : {outer[0], inner[0]}) {
    for (const char* field : {"name", "cat", "ph", "ts", "dur", "pid", "tid"})
      EXPECT_TRUE(e.contains(field)) << field;
    EXPECT_EQ(e.at("cat"), "test");
  }
  const double outerTs = outer[0].at("ts"), outerDur = outer[0].at("dur");
  const double innerTs = inner[0].at("ts"), innerDur = inner[0].at("dur");
  EXPECT_GE(innerDur, 1500.0);  // microseconds
  EXPECT_GE(outerDur, innerDur + 1500.0);
  EXPECT_GE(innerTs, outerTs);
  EXPECT_LE(innerTs + innerDur, outerTs + outerDur);
  EXPECT_EQ(outer[0].at("tid"), inner[0].at("tid"));
  EXPECT_EQ(trackName(doc, outer[0].at("tid")), "main");
}

TEST(Trace, ThreadsGetDistinctTracks) {
  trace::start();
  { trace::Scope scope("work", "test"); }
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i)
    threads.emplace_back([i] {
      trace::nameThread("worker " + std::to_string(i));
      for (int k = 0; k < 100; ++k) {
        trace::Scope scope("work", "test");
      }
    });
  for (auto& t : threads) t.join();
  const json doc = json::parse(trace::toJson());
  trace::stop();
  const auto work = spans(doc, "work");
  ASSERT_EQ(work.size(), 401u);
  std::set<int> tids;
  for (const auto& e : work) tids.insert(e.at("tid").get<int>());
  EXPECT_EQ(tids.size(), 5u);
  std::set<std::string> names;
  for (int tid : tids) names.insert(trackName(doc, tid));
  EXPECT_TRUE(names.count("main") && names.count("worker 0") && names.count("worker 3"));
}

TEST(Trace, NamedTrackTakesExplicitTimesAndFinishWritesAFile) {
  trace::start();
  const int gpu = trace::track("GPU");
  ASSERT_GE(gpu, 0);
  EXPECT_NE(gpu, trace::currentTrack());
  trace::complete(gpu, "scene", "gpu", 1000.0, 250.5);
  test::TempDir dir;
  const auto path = dir.path() / "trace.json";
  ASSERT_TRUE(trace::finish(path));
  EXPECT_FALSE(trace::enabled());
  std::ifstream in(path);
  const json doc = json::parse(in);
  EXPECT_EQ(doc.at("displayTimeUnit"), "ms");
  const auto scene = spans(doc, "scene");
  ASSERT_EQ(scene.size(), 1u);
  EXPECT_EQ(scene[0].at("tid"), gpu);
  EXPECT_DOUBLE_EQ(scene[0].at("ts").get<double>(), 1000.0);
  EXPECT_DOUBLE_EQ(scene[0].at("dur").get<double>(), 250.5);
  EXPECT_EQ(trackName(doc, gpu), "GPU");
}

TEST(Trace, FinishReportsAnUnwritablePath) {
  trace::start();
  { trace::Scope scope("x", "test"); }
  const auto result = trace::finish("/nonexistent-folder/trace.json");
  ASSERT_FALSE(result);
  EXPECT_NE(result.error().message.find("trace.json"), std::string::npos);
  EXPECT_FALSE(trace::enabled());
}

}  // namespace
