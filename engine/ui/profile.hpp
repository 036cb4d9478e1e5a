#pragma once
// Per-frame timings of the editor (`--profile OUT.json`) and their distribution.
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "arap/result.hpp"

namespace engine::ui {

struct FrameSample {
  int frame = 0;
  double wallMs = 0;    // whole frame, start to start
  double localMs = 0;   // local steps of this frame's iterations
  double solveMs = 0;   // global steps
  double uploadMs = 0;  // positions to the GPU
  int iterations = 0;
  double energy = 0;
  // GPU passes (timestamps) of this frame's render.
  double normalsMs = 0, sceneMs = 0, ssaoMs = 0, blurMs = 0, compositeMs = 0;
  double rssMiB = 0;  // the process's resident memory at the end of the frame; 0: unknown
  // Vertices of the panels and the view's marks (Dear ImGui's draw data): triangles the
  // device sets up beside the mesh's.
  int overlayVertices = 0;
};

/// The process's resident set size in bytes (/proc/self/statm); 0 where it cannot be read.
std::size_t residentBytes();

struct Distribution {
  double median = 0, p90 = 0, p99 = 0, max = 0, mean = 0;
};

/// Nearest-rank percentiles; zeros for an empty list.
Distribution distributionOf(std::vector<double> values);

struct Profile {
  std::string mesh;
  std::string backend;
  std::string device;
  unsigned width = 0, height = 0;
  int iterationsPerFrame = 0;
  std::vector<FrameSample> frames;

  /// JSON: the settings, a summary (wall and phase distributions, fps, resident memory at the
  /// first and last frame and its peak) and every frame.
  std::string toJson() const;
  arap::Result<void> write(const std::filesystem::path& path) const;
};

}  // namespace engine::ui
