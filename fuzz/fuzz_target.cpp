// One libFuzzer executable per target; ARAP_FUZZ_TARGET names it ("obj", "scenario", ...).
#include <cstddef>
#include <cstdint>

#include "targets.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  arap::fuzz::runOne(ARAP_FUZZ_TARGET, data, size);
  return 0;
}
