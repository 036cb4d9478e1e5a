// Replays inputs through the fuzz targets without libFuzzer: `fuzz_replay TARGET PATH...`, each
// PATH a file or a folder of files. CTest runs it over fuzz/regressions/TARGET/ in every build,
// so an input that once broke a property keeps being checked (under ASan and UBSan in the
// sanitizer build). A broken property aborts; otherwise it prints how many inputs it ran.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "targets.hpp"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: fuzz_replay TARGET FILE_OR_FOLDER...\n");
    return 2;
  }
  const std::string target = argv[1];
  std::vector<std::filesystem::path> inputs;
  for (int i = 2; i < argc; ++i) {
    const std::filesystem::path path = argv[i];
    if (std::filesystem::is_directory(path)) {
      for (const auto& entry : std::filesystem::directory_iterator(path))
        if (entry.is_regular_file()) inputs.push_back(entry.path());
    } else {
      inputs.push_back(path);
    }
  }
  std::sort(inputs.begin(), inputs.end());
  for (const auto& input : inputs) {
    std::ifstream in(input, std::ios::binary);
    const std::vector<char> bytes{std::istreambuf_iterator<char>(in),
                                  std::istreambuf_iterator<char>()};
    if (!in.eof() && in.fail()) {
      std::fprintf(stderr, "%s: cannot read\n", input.c_str());
      return 2;
    }
    std::fprintf(stderr, "%s\n", input.c_str());  // the last line names the input that aborted
    if (!arap::fuzz::runOne(target, reinterpret_cast<const std::uint8_t*>(bytes.data()),
                            bytes.size())) {
      std::fprintf(stderr, "unknown target %s\n", target.c_str());
      return 2;
    }
  }
  std::printf("%s: %zu inputs replayed\n", target.c_str(), inputs.size());
  return 0;
}
