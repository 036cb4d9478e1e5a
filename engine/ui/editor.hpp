#pragma once
// `arap edit`: the interactive editor (GLFW window, Vulkan swapchain, Dear ImGui panels).
// Kept free of Vulkan and GLFW headers so the CLI can include it cheaply.
#include <cstdint>
#include <filesystem>
#include <string>

#include "arap/result.hpp"

namespace engine::ui {

struct EditorOptions {
  std::filesystem::path input;     // mesh (OBJ/PLY/OFF/STL) or scenario (.json); empty: tube
  std::filesystem::path meshRoot;  // for a scenario's mesh path; empty: see resolveMeshPath
  std::filesystem::path replay;    // script to play, then exit
  std::filesystem::path record;    // where to write this session's events
  std::filesystem::path profile;   // per-frame timings (JSON)
  /// Autosave to this file (a scenario), and offer it at start when a run that did not exit
  /// cleanly left it. Empty: a file of this process in the temporary folder, and none in a
  /// replay (whose runs then stay alike).
  std::filesystem::path autosave;
  std::uint32_t width = 1280;
  std::uint32_t height = 800;
  bool windowGiven = false;     // --window overrides the script's size
  std::string backend = "cpu";  // local step: cpu, gpu or auto
  int iterationsPerFrame = 4;
  /// "fifo", "mailbox", or empty: FIFO for a person (no busy loop), MAILBOX for a replay.
  std::string present;
  bool validation = false;  // Vulkan validation layer
};

/// Runs the editor until the window closes or the script quits. Errors on user input (bad mesh,
/// bad script, no display) come back as an Error; the exit status is the caller's.
arap::Result<void> runEditor(const EditorOptions& options);

}  // namespace engine::ui
