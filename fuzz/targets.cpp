#include "targets.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "arap/mesh_io.hpp"
#include "arap/scenario.hpp"

#ifdef ARAP_FUZZ_SCRIPT
#include "engine/ui/script.hpp"
#endif

namespace arap::fuzz {
namespace {

// Messages name a file, a line and a short token; nothing near this long.
constexpr std::size_t kMaxMessage = 400;

[[noreturn]] void broken(const char* property, const std::string& detail) {
  std::fprintf(stderr, "fuzz property broken: %s\n%.2000s\n", property, detail.c_str());
  std::abort();
}

void checkMessage(const std::string& message) {
  if (message.empty()) broken("an error has a message", "");
  if (message.find('\n') != std::string::npos) broken("an error is one line", message);
  if (message.size() > kMaxMessage) broken("an error is short", message);
}

// What a volume reader gave writes to its own format and reads back the same.
void checkVolumeRoundTrip(const char* name, const Mesh& m) {
  const std::string ext = std::string(name).substr(std::string(name).rfind('.'));
  const std::string again = "again" + ext;
  Result<std::vector<OutputFile>> files = formatMeshFiles(again, m);
  if (!files) broken("a volume read can be written", files.error().message);
  Result<Mesh> back = files->size() == 2 ? readTetGenFromMemory("again.node", (*files)[0].contents,
                                                                "again.ele", (*files)[1].contents)
                                         : readMeshFromMemory(again, (*files)[0].contents);
  if (!back) broken("a written volume reads back", back.error().message);
  if (back->positions != m.positions || back->tetrahedra != m.tetrahedra ||
      back->triangles != m.triangles)
    broken("a written volume reads back equal", name);
}

void checkRead(const char* name, Result<Mesh> mesh) {
  if (!mesh) return checkMessage(mesh.error().message);
  const Mesh& m = *mesh;
  if (m.faceCount() == 0) broken("a mesh read has faces", name);
  if (!m.positions.allFinite()) broken("coordinates are finite", name);
  if (m.triangles.maxCoeff() >= m.vertexCount()) broken("face indices are in range", name);
  if (m.isVolume() && m.tetrahedra.maxCoeff() >= m.vertexCount())
    broken("tetrahedron indices are in range", name);
  const std::string_view ext = std::string_view(name).substr(std::string_view(name).rfind('.'));
  if (ext == ".mesh" || ext == ".msh" || ext == ".node") checkVolumeRoundTrip(name, m);
  // What was read writes and reads back exactly (OBJ keeps vertex order and digits).
  Result<std::string> text = formatMesh("again.obj", m);
  if (!text) broken("a mesh read can be written", text.error().message);
  Result<Mesh> again = readMeshFromMemory("again.obj", *text);
  if (!again) broken("a written mesh reads back", again.error().message);
  if (again->positions != m.positions || again->triangles != m.triangles)
    broken("a written mesh reads back equal", name);
}

void checkMesh(const char* name, std::string_view bytes) {
  checkRead(name, readMeshFromMemory(name, bytes));
}

// A TetGen input is the .node text, a NUL byte, then the .ele text.
void checkTetGen(std::string_view bytes) {
  const std::size_t split = std::min(bytes.find('\0'), bytes.size());
  const std::string_view node = bytes.substr(0, split);
  const std::string_view ele = bytes.substr(std::min(split + 1, bytes.size()));
  checkRead("fuzz.node", readTetGenFromMemory("fuzz.node", node, "fuzz.ele", ele));
}

void checkScenario(std::string_view text) {
  Result<Scenario> s = parseScenario(text, "fuzz.json");
  if (!s) return checkMessage(s.error().message);
  if (Result<void> valid = s->constraints.validate(1u << 20); valid) {
    for (const HandleGroup& h : s->constraints.handles)
      if (!h.transform.rotation().allFinite()) broken("a valid handle turns finitely", "");
  } else {
    checkMessage(valid.error().message);
  }
  const std::string json = toJson(*s);
  Result<Scenario> again = parseScenario(json, "again.json");
  if (!again) broken("a scenario written reads back", again.error().message);
  if (toJson(*again) != json) broken("a scenario reads back equal", json);
}

#ifdef ARAP_FUZZ_SCRIPT
void checkScript(std::string_view text) {
  auto script = engine::ui::parseScript(text, "fuzz.json");
  if (!script) {
    // Messages of this parser echo values (the editor's code): one line is all that is asked.
    if (script.error().message.find('\n') != std::string::npos)
      broken("an error is one line", script.error().message);
    return;
  }
  auto again = engine::ui::parseScript(engine::ui::toJson(*script), "again.json");
  if (!again) broken("a script written reads back", again.error().message);
}
#endif

}  // namespace

const std::vector<std::string_view>& targetNames() {
  static const std::vector<std::string_view> names = {"obj",   "ply",  "off",    "stl",
                                                      "medit", "gmsh", "tetgen", "scenario",
#ifdef ARAP_FUZZ_SCRIPT
                                                      "script"
#endif
  };
  return names;
}

bool runOne(std::string_view target, const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  if (target == "obj") {
    checkMesh("fuzz.obj", bytes);
  } else if (target == "ply") {
    checkMesh("fuzz.ply", bytes);
  } else if (target == "off") {
    checkMesh("fuzz.off", bytes);
  } else if (target == "stl") {
    checkMesh("fuzz.stl", bytes);
  } else if (target == "medit") {
    checkMesh("fuzz.mesh", bytes);
  } else if (target == "gmsh") {
    checkMesh("fuzz.msh", bytes);
  } else if (target == "tetgen") {
    checkTetGen(bytes);
  } else if (target == "scenario") {
    checkScenario(bytes);
#ifdef ARAP_FUZZ_SCRIPT
  } else if (target == "script") {
    checkScript(bytes);
#endif
  } else {
    return false;
  }
  return true;
}

}  // namespace arap::fuzz
