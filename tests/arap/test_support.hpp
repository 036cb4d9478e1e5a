#pragma once
// Shared helpers for tests: where the shared data lives, running the CLI, temporary folders.
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

namespace test {

inline std::filesystem::path sharedDir() {
  return ARAP_SHARED_DIR;
}
inline bool haveShared() {
  return std::filesystem::exists(sharedDir() / "meshes");
}

#define ARAP_REQUIRE_SHARED()                                       \
  do {                                                              \
    if (!::test::haveShared()) GTEST_SKIP() << "no shared/ folder"; \
  } while (0)

/// A fresh folder under the system temp dir, removed when the object goes away.
class TempDir {
 public:
  TempDir() {
    auto base = std::filesystem::temp_directory_path();
    for (;;) {
      path_ =
          base / ("arap-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter()++));
      if (std::filesystem::create_directory(path_)) break;
    }
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  static int& counter() {
    static int c = 0;
    return c;
  }
  std::filesystem::path path_;
};

inline void writeText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

inline std::string readText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct CliResult {
  int status = -1;
  std::string out;
  std::string err;
};

/// Runs the `arap` tool with `args` (already shell-quoted where needed), with `env`
/// ("NAME=value ...") added to its environment.
inline CliResult runCli(const std::string& args, const std::string& env = "") {
  TempDir dir;
  auto outPath = dir / "stdout";
  auto errPath = dir / "stderr";
  std::string cmd = (env.empty() ? "" : "env " + env + " ") + "'" + ARAP_CLI + "' " + args + " >'" +
                    outPath.string() + "' 2>'" + errPath.string() + "' </dev/null";
  int raw = std::system(cmd.c_str());
  CliResult r;
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  r.out = readText(outPath);
  r.err = readText(errPath);
  return r;
}

}  // namespace test
