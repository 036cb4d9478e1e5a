#pragma once
// RGBA8 images in memory and as PNG files (stb), written atomically.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "arap/result.hpp"

namespace engine::render {

struct RgbaImage {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::vector<std::uint8_t> pixels;  // height rows of width × 4 bytes, top row first
};

/// PNG bytes of `image` (empty on an encoder failure).
std::string encodePng(const RgbaImage& image);
arap::Result<void> writePng(const std::filesystem::path& path, const RgbaImage& image);
/// Reads any image stb reads, converted to RGBA8.
arap::Result<RgbaImage> readPng(const std::filesystem::path& path);

}  // namespace engine::render
