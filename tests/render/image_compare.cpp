#include "image_compare.hpp"

#include <algorithm>
#include <cstdlib>
#include <vector>

namespace test {

ImageDifference compareImages(const engine::render::RgbaImage& a,
                              const engine::render::RgbaImage& b) {
  ImageDifference d;
  d.sameSize = a.width == b.width && a.height == b.height && a.pixels.size() == b.pixels.size();
  if (!d.sameSize) return d;
  const std::size_t n = std::size_t(a.width) * a.height;
  d.diff = {a.width, a.height, std::vector<std::uint8_t>(n * 4, 255)};
  std::vector<int> perPixel(n);
  double sum = 0;
  for (std::size_t i = 0; i < n; ++i) {
    int worst = 0;
    for (int c = 0; c < 3; ++c) {
      const int delta = std::abs(int(a.pixels[4 * i + c]) - int(b.pixels[4 * i + c]));
      sum += delta;
      worst = std::max(worst, delta);
      d.diff.pixels[4 * i + c] = std::uint8_t(std::min(255, 4 * delta));
    }
    perPixel[i] = worst;
  }
  d.mean = n ? sum / double(3 * n) : 0;
  if (n) {
    const std::size_t k = std::min(n - 1, std::size_t(0.99 * double(n)));
    std::nth_element(perPixel.begin(), perPixel.begin() + std::ptrdiff_t(k), perPixel.end());
    d.percentile99 = perPixel[k];
  }
  return d;
}

std::string checkGolden(const std::string& name, const engine::render::RgbaImage& actual,
                        double maxMean, double maxPercentile99) {
  const std::filesystem::path golden = std::filesystem::path(ARAP_GOLDEN_DIR) / (name + ".png");
  const char* update = std::getenv("ARAP_UPDATE_GOLDENS");
  if (update && std::string(update) == "1") {
    auto written = engine::render::writePng(golden, actual);
    return written ? std::string() : written.error().message;
  }
  auto expected = engine::render::readPng(golden);
  std::string problem;
  ImageDifference d;
  if (!expected) {
    problem = expected.error().message + " (ARAP_UPDATE_GOLDENS=1 writes it)";
  } else {
    d = compareImages(actual, *expected);
    if (!d.sameSize)
      problem = "size differs from " + golden.string();
    else if (d.mean > maxMean || d.percentile99 > maxPercentile99)
      problem = name + ": mean difference " + std::to_string(d.mean) + " (max " +
                std::to_string(maxMean) + "), 99th percentile " + std::to_string(d.percentile99) +
                " (max " + std::to_string(maxPercentile99) + ")";
  }
  if (problem.empty()) return problem;
  const std::filesystem::path dir = std::filesystem::current_path() / "render-failures";
  std::filesystem::create_directories(dir);
  (void)engine::render::writePng(dir / (name + ".actual.png"), actual);
  if (d.sameSize) (void)engine::render::writePng(dir / (name + ".diff.png"), d.diff);
  return problem + "; see " + dir.string();
}

}  // namespace test
