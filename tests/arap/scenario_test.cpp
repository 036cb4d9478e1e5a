#include "arap/scenario.hpp"

#include <gtest/gtest.h>

#include "arap/test_support.hpp"

namespace {

const char* kGood =
    R"({"name":"t","mesh":"meshes/x.obj","energy":"spokes_and_rims","weights":"uniform",
  "fixed":[0,1],"handles":[{"vertices":[2],"translate":[1,2,3],
  "rotate":{"axis":[0,0,2],"degrees":90,"pivot":[1,0,0]}}],"iterations":7})";

TEST(Scenario, ParsesEveryField) {
  auto s = arap::parseScenario(kGood, "t.json");
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(s->name, "t");
  EXPECT_EQ(s->mesh, "meshes/x.obj");
  EXPECT_EQ(s->energy, arap::EnergyType::SpokesAndRims);
  EXPECT_EQ(s->weights, arap::WeightType::Uniform);
  EXPECT_EQ(s->constraints.fixed, (std::vector<std::uint32_t>{0, 1}));
  ASSERT_EQ(s->constraints.handles.size(), 1u);
  EXPECT_EQ(s->iterations, 7);
  // R(z, 90°)(p − pivot) + pivot + t for p = (2, 0, 0): (1, 1, 0) + (1, 2, 3).
  const Eigen::Vector3d q = s->constraints.handles[0].transform.apply({2, 0, 0});
  EXPECT_NEAR((q - Eigen::Vector3d(2, 3, 3)).norm(), 0, 1e-15);
}

TEST(Scenario, RoundTripsThroughJson) {
  auto s = arap::parseScenario(kGood, "t.json");
  ASSERT_TRUE(s.ok());
  auto again = arap::parseScenario(arap::toJson(*s), "again.json");
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_EQ(again->constraints.fixed, s->constraints.fixed);
  EXPECT_EQ(again->constraints.handles[0].transform.pivot,
            s->constraints.handles[0].transform.pivot);
  EXPECT_EQ(again->constraints.handles[0].transform.degrees, 90);
}

struct BadCase {
  const char* json;
  const char* message;
};

class BadScenario : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadScenario, IsRefusedWithAMessage) {
  auto s = arap::parseScenario(GetParam().json, "bad.json");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().message.rfind("bad.json: ", 0), 0u) << s.error().message;
  EXPECT_NE(s.error().message.find(GetParam().message), std::string::npos) << s.error().message;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BadScenario,
    ::testing::Values(
        BadCase{R"({"mesh":"m.obj","fixed":[0,)", "invalid JSON"},
        BadCase{R"([1,2])", "must be a JSON object"}, BadCase{R"({"fixed":[0]})", "mesh must be"},
        BadCase{R"({"mesh":"m.obj","fixed":[-1]})", "fixed[0] = -1 is negative"},
        BadCase{R"({"mesh":"m.obj","fixed":[1.5]})", "is not an integer"},
        BadCase{R"({"mesh":"m.obj","fixed":["a"]})", "must be a vertex index"},
        BadCase{R"({"mesh":"m.obj","weights":"cot"})", "unknown weights \"cot\""},
        BadCase{R"({"mesh":"m.obj","energy":"rims"})", "unknown energy \"rims\""},
        BadCase{
            R"({"mesh":"m.obj","handles":[{"vertices":[1],"rotate":{"axis":[0,0,0],"degrees":3}}]})",
            "handles[0].rotate.axis is zero"},
        BadCase{R"({"mesh":"m.obj","handles":[{"vertices":[1],"translate":[1,2]}]})",
                "handles[0].translate must be an array of 3 numbers"},
        BadCase{R"({"mesh":"m.obj","handles":[{"vertices":[1],"translate":[1,2,1e999]}]})",
                "invalid JSON"},
        BadCase{R"({"mesh":"m.obj","handles":[{"translate":[1,2,3]}]})", "vertices is missing"},
        BadCase{R"({"mesh":"m.obj","iterations":-3})", "iterations must be"}));

TEST(Constraints, ValidateNamesOutOfRangeVertices) {
  arap::Constraints c;
  c.fixed = {0, 9};
  auto r = c.validate(5);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("fixed vertex 9 is out of range (the mesh has 5 vertices)"),
            std::string::npos);
  c.fixed = {0};
  c.handles.push_back({{7}, {}});
  r = c.validate(5);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("handle 0 vertex 7"), std::string::npos);
}

TEST(Scenario, MeshPathResolvesInOrder) {
  test::TempDir dir;
  std::filesystem::create_directories(dir / "a/scenarios");
  std::filesystem::create_directories(dir / "a/meshes");
  std::filesystem::create_directories(dir / "root/meshes");
  test::writeText(dir / "a/meshes/m.obj", "");
  test::writeText(dir / "root/meshes/m.obj", "");
  arap::Scenario s;
  s.mesh = "meshes/m.obj";
  auto scenarioPath = dir / "a/scenarios/s.json";
  auto parent = arap::resolveMeshPath(s, scenarioPath, {});
  ASSERT_TRUE(parent.ok());
  EXPECT_EQ(std::filesystem::canonical(*parent),
            std::filesystem::canonical(dir / "a/meshes/m.obj"));
  auto root = arap::resolveMeshPath(s, scenarioPath, dir / "root");
  ASSERT_TRUE(root.ok());
  EXPECT_EQ(std::filesystem::canonical(*root),
            std::filesystem::canonical(dir / "root/meshes/m.obj"));
  s.mesh = "meshes/none.obj";
  auto none = arap::resolveMeshPath(s, scenarioPath, {});
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.error().message.find("not found"), std::string::npos);
}

}  // namespace
