#pragma once
// The fuzz targets' bodies, shared by the libFuzzer executables (fuzz_target.cpp) and the
// regression replay run by CTest in every build (replay.cpp). Each feeds one input to one
// parser and checks what must hold whatever the input: no crash, an error is one line of
// bounded length, and what reads back writes and reads again to the same thing. A broken
// property aborts, which libFuzzer and CTest both report.
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

namespace arap::fuzz {

/// Target names: obj, ply, off, stl, medit, gmsh, tetgen (.node text, a NUL byte, .ele text),
/// scenario, and script where the editor's script parser is built in.
const std::vector<std::string_view>& targetNames();

/// Runs one input through `target`; returns false for an unknown target name.
bool runOne(std::string_view target, const std::uint8_t* data, std::size_t size);

}  // namespace arap::fuzz
