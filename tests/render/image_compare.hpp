#pragma once
// Comparing rendered images with goldens: per-pixel absolute differences over RGB.
#include <filesystem>
#include <string>

#include "engine/render/png.hpp"

namespace test {

struct ImageDifference {
  bool sameSize = false;
  double mean = 0;                 // mean |a − b| over all RGB channels, 0–255
  double percentile99 = 0;         // of the per-pixel max channel difference
  engine::render::RgbaImage diff;  // per-pixel difference, amplified ×4, opaque
};

ImageDifference compareImages(const engine::render::RgbaImage& a,
                              const engine::render::RgbaImage& b);

/// Compares `actual` with the golden `name`.png. With ARAP_UPDATE_GOLDENS=1 in the environment
/// it writes the golden instead. On a mismatch it writes NAME.actual.png and NAME.diff.png in
/// render-failures/ under the current folder and returns a message; empty when it matches.
std::string checkGolden(const std::string& name, const engine::render::RgbaImage& actual,
                        double maxMean, double maxPercentile99);

}  // namespace test
