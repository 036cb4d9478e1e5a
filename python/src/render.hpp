#pragma once
// The headless picture of `arap render`, for the Python module.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "arap/mesh.hpp"
#include "arap/result.hpp"

namespace pyarap {

struct RenderRequest {
  arap::Mesh rest;                  // what the rest wireframe shows, and the triangles
  arap::Positions pose;             // #V by 3: the pose drawn
  std::vector<std::uint8_t> flags;  // #V or empty: 0 free, 1 fixed (blue), 2 handle (orange)
  std::uint32_t width = 1280;
  std::uint32_t height = 800;
  bool showRest = false;
  std::string device;  // Vulkan device name (substring); empty: the default choice
};

/// What went wrong: a device problem, a file that could not be written, or a bad argument.
enum class RenderFailure { None, BadInput, Device, File };

/// Renders as `arap render` does (home view framing rest and pose together, 4× MSAA, SSAO) and
/// writes a PNG to `path`. On failure `failure` says which kind it was.
arap::Result<void> renderPng(const RenderRequest& request, const std::filesystem::path& path,
                             RenderFailure& failure);

}  // namespace pyarap
