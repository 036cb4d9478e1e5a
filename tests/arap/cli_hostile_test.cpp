// Hostile input and awkward outputs through the `arap` tool (issue 10): bad input exits 2 with
// exactly one readable `error:` line, never hangs, writes nothing and replaces nothing.
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "arap/generate.hpp"
#include "arap/mesh_io.hpp"
#include "arap/scenario.hpp"
#include "arap/test_support.hpp"

namespace {

namespace fs = std::filesystem;

// Shell-quoted (built up in steps: GCC 12 warns wrongly about "'" + string + "'").
std::string q(const fs::path& p) {
  std::string quoted = p.string();
  quoted.insert(quoted.begin(), '\'');
  quoted.push_back('\'');
  return quoted;
}

// The tool under a time limit: a hang shows as status 137 instead of a stuck test.
test::CliResult run(const std::string& args) {
  return test::runCli(args, "timeout -s KILL 30");
}

std::vector<std::string> folderEntries(const fs::path& folder) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(folder))
    names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// Exit 2, one line on stderr starting "error: ", holding `message`, with no control byte other
// than its newline and nothing that is not UTF-8's printable range.
void expectOneErrorLine(const test::CliResult& r, const std::string& message) {
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(message), std::string::npos) << r.err;
  for (char c : r.err)
    EXPECT_TRUE(static_cast<unsigned char>(c) >= 0x20 || c == '\n')
        << "raw control byte " << int(c) << " in " << r.err;
  EXPECT_LE(r.err.size(), 1100u);
}

// A tube and a scenario that bends it, in a fresh folder.
struct Case {
  test::TempDir dir;
  fs::path scenario = dir / "tube.json";
  arap::Scenario s;

  Case() {
    const arap::Mesh tube = arap::makeTube(16, 8);
    EXPECT_TRUE(arap::writeMesh(dir / "tube.obj", tube).ok());
    s = arap::makeBendScenario(tube);
    s.mesh = "tube.obj";
    s.iterations = 3;
    test::writeText(scenario, arap::toJson(s));
  }
  // The scenario with `edit` applied to its JSON.
  void rewrite(const std::function<void(nlohmann::json&)>& edit) {
    auto doc = nlohmann::json::parse(arap::toJson(s));
    edit(doc);
    test::writeText(scenario, doc.dump());
  }
  std::string deform(const std::string& extra) const {
    return "deform " + q(scenario) + " --backend cpu " + extra;
  }
};

// Defect 3: a FIFO blocked forever, as a mesh, a scenario, or a scenario's absolute mesh path.
TEST(CliHostile, FifoInputsAreRefusedWithoutBlocking) {
  Case c;
  ASSERT_EQ(::mkfifo((c.dir / "fifo.obj").c_str(), 0600), 0);
  ASSERT_EQ(::mkfifo((c.dir / "fifo.json").c_str(), 0600), 0);
  expectOneErrorLine(run("check " + q(c.dir / "fifo.obj")), "a named pipe (FIFO), not a regular");
  expectOneErrorLine(run("deform " + q(c.dir / "fifo.json")), "a named pipe (FIFO), not a regular");
  c.rewrite([&](nlohmann::json& doc) { doc["mesh"] = (c.dir / "fifo.obj").string(); });
  expectOneErrorLine(run(c.deform("-o " + q(c.dir / "out.obj"))),
                     "fifo.obj is a named pipe (FIFO), not a mesh file");
  EXPECT_FALSE(fs::exists(c.dir / "out.obj"));
}

// Defect 4: /dev/zero as a scenario was read until memory ran out (exit 1).
TEST(CliHostile, DeviceAsScenarioIsBadInput) {
  expectOneErrorLine(run("deform /dev/zero"), "/dev/zero: a character device, not a regular file");
}

// Defect 13: a folder as a scenario said "unexpected end of input"; a folder or a device as the
// mesh said "not found".
TEST(CliHostile, FoldersAndDevicesAreNamedAsSuch) {
  Case c;
  fs::create_directory(c.dir / "folder.json");
  expectOneErrorLine(run("deform " + q(c.dir / "folder.json")), "a folder, not a regular file");
  expectOneErrorLine(run("check " + q(c.dir.path())), "unknown mesh format");
  fs::create_directory(c.dir / "folder.obj");
  expectOneErrorLine(run("check " + q(c.dir / "folder.obj")), "a folder, not a regular file");
  c.rewrite([](nlohmann::json& doc) { doc["mesh"] = "folder.obj"; });
  expectOneErrorLine(run(c.deform("")), "folder.obj is a folder, not a mesh file");
  c.rewrite([](nlohmann::json& doc) { doc["mesh"] = "/dev/null"; });
  expectOneErrorLine(run(c.deform("")), "/dev/null is a character device, not a mesh file");
}

// Defect 2: a value nested 100,000 deep crashed `deform` (stack overflow in the message).
TEST(CliHostile, DeeplyNestedScenarioExitsTwo) {
  Case c;
  const std::string deep(100'000, '[');
  test::writeText(c.scenario,
                  R"({"mesh":"tube.obj","energy":)" + deep + std::string(100'000, ']') + "}");
  expectOneErrorLine(run(c.deform("")), "nested deeper than 64 levels");
}

// Defect 6: a report that could not be written left the mesh written before it.
TEST(CliHostile, FailedReportLeavesNoMesh) {
  Case c;
  const auto entries = folderEntries(c.dir.path());
  expectOneErrorLine(
      run(c.deform("-o " + q(c.dir / "out.obj") + " --report " + q(c.dir / "missing" / "r.json"))),
      "cannot write (No such file or directory)");
  fs::create_directory(c.dir / "taken.json");
  expectOneErrorLine(
      run(c.deform("-o " + q(c.dir / "out.obj") + " --report " + q(c.dir / "taken.json"))),
      "taken.json: a folder, not a regular file; not replaced");
  fs::remove(c.dir / "taken.json");
  EXPECT_EQ(folderEntries(c.dir.path()), entries);

  // An existing mesh survives a failed report unchanged.
  test::writeText(c.dir / "out.obj", "previous");
  expectOneErrorLine(
      run(c.deform("-o " + q(c.dir / "out.obj") + " --report " + q(c.dir / "missing" / "r.json"))),
      "r.json: cannot write");
  EXPECT_EQ(test::readText(c.dir / "out.obj"), "previous");
}

// Defect 7: `-o s.obj --report s.obj` exited 0 with the mesh replaced by the report.
TEST(CliHostile, OutputAndReportOnOneFileIsRefused) {
  Case c;
  test::writeText(c.dir / "s.obj", "previous");
  expectOneErrorLine(run(c.deform("-o " + q(c.dir / "s.obj") + " --report " + q(c.dir / "s.obj"))),
                     "named twice as an output");
  EXPECT_EQ(test::readText(c.dir / "s.obj"), "previous");
  // Also when the two spellings differ.
  expectOneErrorLine(
      run(c.deform("-o " + q(c.dir / "s.obj") + " --report " + q(c.dir / "." / "s.obj"))),
      "the same file");
  EXPECT_EQ(test::readText(c.dir / "s.obj"), "previous");
  fs::create_symlink(c.dir / "s.obj", c.dir / "link.obj");
  expectOneErrorLine(
      run(c.deform("-o " + q(c.dir / "s.obj") + " --report " + q(c.dir / "link.obj"))),
      "the same file");
  EXPECT_EQ(test::readText(c.dir / "s.obj"), "previous");
}

// Defect 8: the rename replaced whatever stood at the destination.
TEST(CliHostile, DestinationThatIsNoRegularFileIsNotReplaced) {
  Case c;
  ASSERT_EQ(::mkfifo((c.dir / "fifo.obj").c_str(), 0600), 0);
  expectOneErrorLine(run(c.deform("-o " + q(c.dir / "fifo.obj"))),
                     "a named pipe (FIFO), not a regular file; not replaced");
  EXPECT_TRUE(fs::is_fifo(c.dir / "fifo.obj"));
  fs::create_symlink("/dev/full", c.dir / "full.json");
  expectOneErrorLine(run(c.deform("--report " + q(c.dir / "full.json"))),
                     "a link to a character device, not replaced");
  EXPECT_TRUE(fs::is_symlink(c.dir / "full.json"));
  fs::create_symlink(c.dir / "nowhere.json", c.dir / "dangling.json");
  expectOneErrorLine(run(c.deform("--report " + q(c.dir / "dangling.json"))),
                     "a link to nothing, not replaced");
  EXPECT_FALSE(fs::exists(c.dir / "nowhere.json"));
  // Checked without writing: the test must not replace /dev/null if the check were gone.
  auto devNull = arap::checkDestination("/dev/null");
  ASSERT_FALSE(devNull.ok());
  EXPECT_EQ(devNull.error().message,
            "/dev/null: a character device, not a regular file; not replaced");
  EXPECT_EQ(folderEntries(c.dir.path()),
            (std::vector<std::string>{"dangling.json", "fifo.obj", "full.json", "tube.json",
                                      "tube.obj"}));
}

TEST(CliHostile, LinkToARegularFileIsWrittenThrough) {
  Case c;
  fs::create_directory(c.dir / "real");
  test::writeText(c.dir / "real" / "r.json", "old");
  fs::create_symlink(c.dir / "real" / "r.json", c.dir / "r.json");
  auto r = run(c.deform("--report " + q(c.dir / "r.json")));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::is_symlink(c.dir / "r.json"));
  EXPECT_TRUE(nlohmann::json::parse(test::readText(c.dir / "real" / "r.json")).contains("energy"));
}

// Defect 9: an axis whose norm overflowed collapsed the handle onto its pivot, with exit 0.
TEST(CliHostile, HugeRotationAxisTurnsLikeAUnitOne) {
  Case c;
  c.rewrite([](nlohmann::json& doc) {
    doc["handles"][0]["rotate"]["axis"] = {0, 0, 1};
    doc["iterations"] = 0;
  });
  ASSERT_EQ(run(c.deform("-o " + q(c.dir / "unit.obj"))).status, 0);
  c.rewrite([](nlohmann::json& doc) {
    doc["handles"][0]["rotate"]["axis"] = {0, 0, 1e200};
    doc["iterations"] = 0;
  });
  auto r = run(c.deform("-o " + q(c.dir / "huge.obj")));
  ASSERT_EQ(r.status, 0) << r.err;
  auto unit = arap::readMesh(c.dir / "unit.obj");
  auto huge = arap::readMesh(c.dir / "huge.obj");
  ASSERT_TRUE(unit.ok() && huge.ok());
  EXPECT_EQ(unit->positions, huge->positions);
}

// Defect 10: finite input, non-finite result, exit 0 (or a message blaming the output file).
TEST(CliHostile, NonFiniteOutcomesNameTheScenarioField) {
  Case c;
  c.rewrite([](nlohmann::json& doc) { doc["handles"][0]["translate"] = {1e200, 0, 0}; });
  auto r = run(c.deform("-o " + q(c.dir / "out.obj") + " --report " + q(c.dir / "r.json")));
  expectOneErrorLine(r, "handles[0].translate is too large");
  EXPECT_EQ(r.err.find("out.obj"), std::string::npos) << r.err;
  c.rewrite([](nlohmann::json& doc) { doc["handles"][0]["rotate"]["pivot"] = {1e308, 0, 0}; });
  expectOneErrorLine(run(c.deform("-o " + q(c.dir / "out.obj"))),
                     "handles[0].rotate.pivot is too large");
  EXPECT_FALSE(fs::exists(c.dir / "out.obj"));
  EXPECT_FALSE(fs::exists(c.dir / "r.json"));

  // A huge angle is still an angle: a finite result.
  c.rewrite([](nlohmann::json& doc) { doc["handles"][0]["rotate"]["degrees"] = 1e308; });
  r = run(c.deform("--report " + q(c.dir / "r.json")));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(nlohmann::json::parse(test::readText(c.dir / "r.json"))["energy"].is_number());

  // A mesh too large for doubles: the result is named, not the output file.
  test::writeText(c.dir / "far.obj",
                  "v 0 0 0\nv 1e300 0 0\nv 0 1e300 0\nv 0 0 1e300\nf 1 2 3\nf 1 3 4\nf 1 4 2\n"
                  "f 2 4 3\n");
  // (A few iterations: left to converge, the solver iterates on NaN energies until its cap.)
  test::writeText(c.scenario, R"({"mesh":"far.obj","fixed":[0],"handles":[{"vertices":[1]}]})");
  r = run(c.deform("--iterations 3 -o " + q(c.dir / "far_out.obj")));
  expectOneErrorLine(r, "handles[0] puts vertex 1 at a target too far out (beyond 1e100)");
  EXPECT_EQ(r.err.find("far_out.obj"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(c.dir / "far_out.obj"));
}

// Defect 12: messages echoed raw bytes (NUL, 0xFF, ESC sequences), and a scenario name with
// CR/LF faked extra output lines.
TEST(CliHostile, MessagesEscapeRawBytes) {
  Case c;
  test::writeText(c.dir / "bad.obj", std::string("v 0 0 \xff\x1b[2J\x00x\n", 14));
  auto r = run("check " + q(c.dir / "bad.obj"));
  expectOneErrorLine(r, "bad number '\\xff\\x1b[2J\\x00x' in vertex");
  const fs::path odd = c.dir / "a\x1b]0;title\x07.obj";
  test::writeText(odd, "v 1 2\n");
  expectOneErrorLine(run("check " + q(odd)), "a\\x1b]0;title\\x07.obj:1:");

  c.rewrite([](nlohmann::json& doc) { doc["name"] = "fake\r\nerror: injected\x1b[2J"; });
  r = run(c.deform(""));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(r.err.find('\r'), std::string::npos) << r.err;
  EXPECT_EQ(r.err.rfind("fake\\r\\nerror: injected\\x1b[2J: ", 0), 0u) << r.err;
}

// Defect 13: CLI11's range message printed all 309 digits of a number.
TEST(CliHostile, LongNumbersInOptionMessagesAreShortened) {
  Case c;
  // CLI11's NonNegativeNumber prints its upper bound, the largest double, in full.
  auto r = run(c.deform("--iterations -5"));
  expectOneErrorLine(r,
                     "--iterations: Value -5 not in range 0.000000 to 179769313486...(309 digits)");
  EXPECT_LT(r.err.size(), 200u) << r.err;
}

// Defect 13: a failed run printed `vulkan: using ...` before its error line.
TEST(CliHostile, FailedGpuRunPrintsOnlyTheError) {
  Case c;
  auto r = test::runCli("deform " + q(c.scenario) + " --backend gpu -o " +
                        q(c.dir / "missing" / "out.obj"));
  if (r.err.find("Vulkan") != std::string::npos && r.err.find("missing") == std::string::npos)
    GTEST_SKIP() << "no Vulkan device here: " << r.err;
  expectOneErrorLine(r, "cannot write");
}

}  // namespace
