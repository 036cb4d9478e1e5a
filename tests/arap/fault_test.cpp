// Faults around the `arap` tool's files: a full file system, signals during a write, unreadable
// and non-regular inputs. Each run ends in exit 2 (or the signal) with nothing written and
// nothing left behind.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/inotify.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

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

std::vector<std::string> folderEntries(const fs::path& folder) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(folder))
    names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// A bend scenario on a tube of `segments` x `sides`, in a fresh folder.
struct Case {
  test::TempDir dir;
  fs::path scenario = dir / "tube.json";

  explicit Case(int segments = 16, int sides = 8, int iterations = 3) {
    const arap::Mesh tube = arap::makeTube(segments, sides);
    EXPECT_TRUE(arap::writeMesh(dir / "tube.obj", tube).ok());
    arap::Scenario s = arap::makeBendScenario(tube);
    s.mesh = "tube.obj";
    s.iterations = iterations;
    test::writeText(scenario, arap::toJson(s));
  }
};

// `command` through sh, for shell limits such as ulimit; stdout and stderr captured.
test::CliResult runShell(const std::string& command) {
  test::TempDir dir;
  test::writeText(dir / "run.sh", command + "\n");
  const std::string full =
      "sh " + q(dir / "run.sh") + " >" + q(dir / "out") + " 2>" + q(dir / "err") + " </dev/null";
  const int raw = std::system(full.c_str());
  test::CliResult r;
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  r.out = test::readText(dir / "out");
  r.err = test::readText(dir / "err");
  return r;
}

// A full file system, as a file-size limit: the mesh and report write fail with EFBIG (the CLI
// ignores SIGXFSZ, which would otherwise kill it and leave the temporary file behind).
TEST(Fault, FileSizeLimitGivesExitTwoAndLeavesNothing) {
  Case c;
  test::writeText(c.dir / "out.obj", "previous");
  const auto before = folderEntries(c.dir.path());
  auto r =
      runShell("ulimit -f 4; exec '" + std::string(ARAP_CLI) + "' deform " + q(c.scenario) +
               " --backend cpu -o " + q(c.dir / "out.obj") + " --report " + q(c.dir / "r.json"));
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(r.err, "error: " + (c.dir / "out.obj").string() + ": cannot write (File too large)\n");
  EXPECT_EQ(test::readText(c.dir / "out.obj"), "previous");
  EXPECT_EQ(folderEntries(c.dir.path()), before);
}

// Starts `arap ARGS...` without a shell, its output discarded.
pid_t spawn(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>("arap"));
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    // As from a terminal: a test runner started in the background may ignore SIGINT.
    ::signal(SIGINT, SIG_DFL);
    ::signal(SIGTERM, SIG_DFL);
    const int null = ::open("/dev/null", O_RDWR);
    ::dup2(null, 0);
    ::dup2(null, 1);
    ::dup2(null, 2);
    ::execv(ARAP_CLI, argv.data());
    ::_exit(127);
  }
  return pid;
}

// Waits until a file whose name starts with `prefix` is created in the watched folder.
bool waitForCreation(int watch, const std::string& prefix, int timeoutMs) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeoutMs);
  alignas(inotify_event) char buffer[4096];
  while (std::chrono::steady_clock::now() < deadline) {
    pollfd p{watch, POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;
    const ssize_t got = ::read(watch, buffer, sizeof buffer);
    for (ssize_t at = 0; at < got;) {
      const auto* event = reinterpret_cast<const inotify_event*>(buffer + at);
      if (event->len > 0 && std::string(event->name).rfind(prefix, 0) == 0) return true;
      at += static_cast<ssize_t>(sizeof(inotify_event) + event->len);
    }
  }
  return false;
}

// A signal while the mesh is being written: the process dies of it and its temporary goes.
void signalDuringWrite(int signal) {
  // A mesh large enough that writing it takes a while after its temporary appears, with every
  // vertex but one fixed so that the run before the write is short.
  Case c(700, 140, 0);
  const std::size_t vertices = arap::makeTube(700, 140).vertexCount();
  std::string fixed;
  for (std::size_t v = 1; v < vertices; ++v) fixed += (v > 1 ? "," : "") + std::to_string(v);
  test::writeText(c.scenario, R"({"mesh":"tube.obj","iterations":0,"fixed":[)" + fixed + "]}");
  const auto before = folderEntries(c.dir.path());
  for (int attempt = 0; attempt < 3; ++attempt) {
    const int watch = ::inotify_init1(IN_CLOEXEC | IN_NONBLOCK);
    ASSERT_GE(watch, 0);
    ASSERT_GE(::inotify_add_watch(watch, c.dir.path().c_str(), IN_CREATE), 0);
    const pid_t pid = spawn(
        {"deform", c.scenario.string(), "--backend", "cpu", "-o", (c.dir / "out.obj").string()});
    ASSERT_GT(pid, 0);
    const bool seen = waitForCreation(watch, ".out.obj.tmp-", 120'000);
    if (seen) ::kill(pid, signal);
    int status = 0;
    ::waitpid(pid, &status, 0);
    ::close(watch);
    ASSERT_TRUE(seen) << "no temporary file appeared";
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
      fs::remove(c.dir / "out.obj");  // the write won the race; try again
      continue;
    }
    ASSERT_TRUE(WIFSIGNALED(status)) << "status " << status;
    EXPECT_EQ(WTERMSIG(status), signal);
    EXPECT_EQ(folderEntries(c.dir.path()), before);
    return;
  }
  GTEST_SKIP() << "the write finished before the signal three times";
}

TEST(Fault, SigtermDuringAWriteRemovesTheTemporary) {
  signalDuringWrite(SIGTERM);
}

TEST(Fault, SigintDuringAWriteRemovesTheTemporary) {
  signalDuringWrite(SIGINT);
}

// Unreadable and non-regular inputs.
TEST(Fault, UnreadableAndNonRegularInputs) {
  Case c;
  fs::create_symlink("/dev/zero", c.dir / "zero.obj");
  auto zero = test::runCli("check " + q(c.dir / "zero.obj"), "timeout -s KILL 30");
  EXPECT_EQ(zero.status, 2);
  EXPECT_EQ(zero.err, "error: " + (c.dir / "zero.obj").string() +
                          ": a character device, not a regular file\n");

  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  const std::string socketPath = (c.dir / "s.obj").string();
  ASSERT_LT(socketPath.size(), sizeof address.sun_path);
  std::copy(socketPath.begin(), socketPath.end(), address.sun_path);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
  auto socket = test::runCli("check " + q(c.dir / "s.obj"), "timeout -s KILL 30");
  ::close(fd);
  EXPECT_EQ(socket.status, 2);
  EXPECT_NE(socket.err.find("a socket, not a regular file"), std::string::npos) << socket.err;

  fs::permissions(c.dir / "tube.obj", fs::perms::none);
  fs::permissions(c.scenario, fs::perms::none);
  if (::geteuid() == 0) {
    fs::permissions(c.dir / "tube.obj", fs::perms::owner_read | fs::perms::owner_write);
    GTEST_SKIP() << "root reads files whatever their permissions";
  }
  auto mesh = test::runCli("check " + q(c.dir / "tube.obj"));
  EXPECT_EQ(mesh.status, 2);
  EXPECT_EQ(mesh.err,
            "error: " + (c.dir / "tube.obj").string() + ": cannot open (Permission denied)\n");
  auto scenario = test::runCli("deform " + q(c.scenario));
  EXPECT_EQ(scenario.status, 2);
  EXPECT_EQ(scenario.err, "error: " + c.scenario.string() + ": cannot open (Permission denied)\n");
}

}  // namespace
