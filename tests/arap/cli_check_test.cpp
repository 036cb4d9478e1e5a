// `arap check`: report on stdout with exit 0, one error line on stderr with exit 2.
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "arap/test_support.hpp"

namespace {

std::string quote(const std::filesystem::path& path) {
  std::string quoted = path.string();
  quoted.insert(0, 1, '\'');
  quoted.push_back('\'');
  return quoted;
}

TEST(CliCheck, PrintsTheTextReport) {
  ARAP_REQUIRE_SHARED();
  const test::CliResult r =
      test::runCli("check " + quote(test::sharedDir() / "meshes" / "dino.obj"));
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("vertices                14066\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("non-manifold edges      4\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("non-manifold vertices   6\n"), std::string::npos) << r.out;
  EXPECT_EQ(r.err, "");
}

TEST(CliCheck, PrintsJson) {
  ARAP_REQUIRE_SHARED();
  const test::CliResult r =
      test::runCli("check --json " + quote(test::sharedDir() / "meshes" / "square_21.obj"));
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json json = nlohmann::json::parse(r.out);
  EXPECT_EQ(json.at("vertices"), 441);
  EXPECT_EQ(json.at("boundary_loops"), 1);
  EXPECT_EQ(json.at("genus"), 0);
}

TEST(CliCheck, WorksWithoutSharedData) {
  test::TempDir dir;
  test::writeText(dir / "tri.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  const test::CliResult r = test::runCli("check --json " + quote(dir / "tri.off"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out).at("boundary_edges"), 3);
}

TEST(CliCheck, BadLineExitsTwoWithOneErrorLine) {
  test::TempDir dir;
  test::writeText(dir / "bad.obj", "v 0 0 0\nv 1 0 0\nv 0 one 0\nf 1 2 3\n");
  const test::CliResult r = test::runCli("check " + quote(dir / "bad.obj"));
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "error: " + (dir / "bad.obj").string() + ":3: bad number 'one' in vertex\n");
  EXPECT_EQ(r.out, "");
}

TEST(CliCheck, MissingFileExitsTwo) {
  test::TempDir dir;
  const test::CliResult r = test::runCli("check --json " + quote(dir / "none.obj"));
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "error: " + (dir / "none.obj").string() +
                       ": cannot open (No such file or directory)\n");
}

TEST(CliCheck, MissingArgumentExitsTwo) {
  const test::CliResult r = test::runCli("check");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("error: "), std::string::npos);
}

}  // namespace
