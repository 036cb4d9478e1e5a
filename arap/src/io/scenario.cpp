#include "arap/scenario.hpp"

#include <cmath>
#include <limits>
#include <optional>
#include <system_error>

#include <nlohmann/json.hpp>

#include "arap/file_io.hpp"

namespace arap {

namespace {

using nlohmann::json;

// Parsing errors carry a path into the document ("handles[0].rotate.axis[2]").
struct Bad {
  std::string message;
};

// Deeper than any scenario needs, shallow enough that nothing recursive can run out of stack.
constexpr int kMaxDepth = 64;

// A bad value as a message shows it: strings quoted and cut short, containers by their kind
// (dumping one whole could be megabytes, and recursion as deep as its nesting).
std::string describe(const json& j) {
  constexpr std::size_t kMaxShown = 40;
  if (j.is_string()) {
    const auto& text = j.get_ref<const std::string&>();
    // Cut short, the text may end inside a UTF-8 sequence: dump replaces it rather than throw.
    const bool cut = text.size() > kMaxShown;
    return json(text.substr(0, kMaxShown)).dump(-1, ' ', false, json::error_handler_t::replace) +
           (cut ? "..." : "");
  }
  if (j.is_array()) return "an array";
  if (j.is_object()) return "an object";
  return j.dump();  // a number, true, false or null: short
}

double number(const json& j, const std::string& where) {
  if (!j.is_number()) throw Bad{where + " must be a number"};
  const double v = j.get<double>();
  if (!std::isfinite(v)) throw Bad{where + " is not finite"};
  return v;
}

Eigen::Vector3d vec3(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3) throw Bad{where + " must be an array of 3 numbers"};
  return {number(j[0], where + "[0]"), number(j[1], where + "[1]"), number(j[2], where + "[2]")};
}

std::vector<std::uint32_t> indices(const json& j, const std::string& where) {
  if (!j.is_array()) throw Bad{where + " must be an array of vertex indices"};
  std::vector<std::uint32_t> out;
  out.reserve(j.size());
  for (std::size_t k = 0; k < j.size(); ++k) {
    const json& v = j[k];
    const std::string at = where + "[" + std::to_string(k) + "]";
    if (v.is_number_float()) {
      const double d = v.get<double>();
      if (!std::isfinite(d)) throw Bad{at + " is not finite"};
      if (d != std::floor(d)) throw Bad{at + " = " + v.dump() + " is not an integer"};
    } else if (!v.is_number_integer()) {
      throw Bad{at + " must be a vertex index"};
    }
    const double d = v.get<double>();
    if (d < 0) throw Bad{at + " = " + v.dump() + " is negative"};
    if (d > std::numeric_limits<std::uint32_t>::max() - 1.0) throw Bad{at + " is out of range"};
    out.push_back(static_cast<std::uint32_t>(d));
  }
  return out;
}

const json* member(const json& j, const char* key) {
  auto it = j.find(key);
  return it == j.end() ? nullptr : &*it;
}

Scenario parse(const json& doc) {
  if (!doc.is_object()) throw Bad{"the scenario must be a JSON object"};
  Scenario s;
  if (auto* name = member(doc, "name")) {
    if (!name->is_string()) throw Bad{"name must be a string"};
    s.name = name->get<std::string>();
  }
  const json* mesh = member(doc, "mesh");
  if (!mesh || !mesh->is_string() || mesh->get<std::string>().empty())
    throw Bad{"mesh must be a non-empty string (path of the mesh file)"};
  s.mesh = mesh->get<std::string>();
  if (s.mesh.find('\0') != std::string::npos) throw Bad{"mesh must not contain a NUL character"};
  if (auto* e = member(doc, "energy")) {
    auto type = e->is_string() ? parseEnergyType(e->get<std::string>()) : std::nullopt;
    if (!type)
      throw Bad{"unknown energy " + describe(*e) +
                " (spokes, spokes_and_rims, sr_arap or elements)"};
    s.energy = *type;
  }
  if (auto* a = member(doc, "sr_alpha")) {
    s.srAlpha = number(*a, "sr_alpha");
    if (s.srAlpha < 0) throw Bad{"sr_alpha must be ≥ 0"};
  }
  if (auto* d = member(doc, "dimension")) {
    if (!d->is_number_integer() || (d->get<long long>() != 2 && d->get<long long>() != 3))
      throw Bad{"dimension must be 2 or 3, not " + describe(*d)};
    s.dimension = static_cast<int>(d->get<long long>());
  }
  if (auto* w = member(doc, "weights")) {
    auto type = w->is_string() ? parseWeightType(w->get<std::string>()) : std::nullopt;
    if (!type) throw Bad{"unknown weights " + describe(*w) + " (cotan, cotan_clamped or uniform)"};
    s.weights = *type;
  }
  if (auto* f = member(doc, "fixed")) s.constraints.fixed = indices(*f, "fixed");
  if (auto* hs = member(doc, "handles")) {
    if (!hs->is_array()) throw Bad{"handles must be an array"};
    for (std::size_t g = 0; g < hs->size(); ++g) {
      const json& h = (*hs)[g];
      const std::string at = "handles[" + std::to_string(g) + "]";
      if (!h.is_object()) throw Bad{at + " must be an object"};
      HandleGroup group;
      const json* vs = member(h, "vertices");
      if (!vs) throw Bad{at + ".vertices is missing"};
      group.vertices = indices(*vs, at + ".vertices");
      if (auto* t = member(h, "translate")) group.transform.translate = vec3(*t, at + ".translate");
      if (auto* r = member(h, "rotate")) {
        if (!r->is_object()) throw Bad{at + ".rotate must be an object"};
        const json* axis = member(*r, "axis");
        const json* degrees = member(*r, "degrees");
        if (!axis || !degrees) throw Bad{at + ".rotate needs axis and degrees"};
        group.transform.axis = vec3(*axis, at + ".rotate.axis");
        // The largest component, not norm(): [1e-170, 0, 0] is a fine axis whose norm squared
        // underflows to zero.
        if (group.transform.axis.cwiseAbs().maxCoeff() == 0) throw Bad{at + ".rotate.axis is zero"};
        group.transform.degrees = number(*degrees, at + ".rotate.degrees");
        if (auto* pivot = member(*r, "pivot"))
          group.transform.pivot = vec3(*pivot, at + ".rotate.pivot");
      }
      s.constraints.handles.push_back(std::move(group));
    }
  }
  if (auto* it = member(doc, "iterations")) {
    if (!it->is_number_integer() || it->get<long long>() < 0)
      throw Bad{"iterations must be a non-negative integer"};
    s.iterations = static_cast<int>(std::min<long long>(it->get<long long>(), 1'000'000'000));
  }
  return s;
}

}  // namespace

Result<Scenario> parseScenario(std::string_view text, const std::string& source) {
  json doc;
  try {
    const json::parser_callback_t limitDepth = [](int depth, json::parse_event_t event, json&) {
      if (depth >= kMaxDepth &&
          (event == json::parse_event_t::object_start || event == json::parse_event_t::array_start))
        throw Bad{"values nested deeper than " + std::to_string(kMaxDepth) + " levels"};
      return true;
    };
    doc = json::parse(text, limitDepth);
  } catch (const Bad& bad) {
    return makeError(source + ": invalid JSON: " + bad.message);
  } catch (const json::exception& e) {  // parse_error, or out_of_range for a number like 1e999
    std::string what = e.what();
    // Drop nlohmann's "[json.exception.parse_error.101] " prefix; keep its line and column.
    if (auto pos = what.find("] "); pos != std::string::npos) what = what.substr(pos + 2);
    // nlohmann quotes the whole token it was reading ("last read: '...'"), however long.
    constexpr std::size_t kMaxShown = 160;
    if (what.size() > kMaxShown) what = what.substr(0, kMaxShown) + "...";
    return makeError(source + ": invalid JSON: " + what);
  }
  try {
    return parse(doc);
  } catch (const Bad& bad) {
    return makeError(source + ": " + bad.message);
  } catch (const json::exception& e) {
    return makeError(source + ": " + e.what());
  }
}

namespace {

// Why the scenario's targets leave the plane z = const (a handle translated along z or turned
// about another axis than z); empty when they keep it.
std::string outOfPlane(const Scenario& s) {
  for (std::size_t g = 0; g < s.constraints.handles.size(); ++g) {
    const RigidTransform& t = s.constraints.handles[g].transform;
    const std::string at = "handles[" + std::to_string(g) + "]";
    if (t.translate.z() != 0)
      return at +
             ".translate moves out of the plane of a planar (dimension 2) scenario: its z "
             "must be 0";
    if (t.degrees != 0 && (t.axis.x() != 0 || t.axis.y() != 0))
      return at +
             ".rotate turns out of the plane of a planar (dimension 2) scenario: its axis "
             "must be ±z";
  }
  return {};
}

}  // namespace

Result<int> resolveDimension(const Scenario& s, const Mesh& mesh) {
  // Unsaid, a flat surface whose targets stay in its plane is planar; one bent out of its
  // plane (a sheet lifted at a corner) is a 3D problem like any other.
  const std::string leaves = outOfPlane(s);
  const int dimension = s.dimension != 0 ? s.dimension : isPlanar(mesh) && leaves.empty() ? 2 : 3;
  if (std::string why = checkModelOptions(mesh, s.energy, dimension); !why.empty())
    return makeError(why);
  // A planar model's rotations are about z and its pose stays in the plane, so the targets
  // must stay there too.
  if (dimension == 2 && !leaves.empty()) return makeError(leaves);
  return dimension;
}

Result<Scenario> loadScenario(const std::filesystem::path& path) {
  Result<std::string> text = readRegularFile(path, kMaxScenarioBytes);
  if (!text) return text.error();
  return parseScenario(*text, path.string());
}

std::string toJson(const Scenario& s) {
  auto v3 = [](const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); };
  json doc = {{"name", s.name},
              {"mesh", s.mesh},
              {"energy", std::string(toString(s.energy))},
              {"weights", std::string(toString(s.weights))},
              {"fixed", s.constraints.fixed},
              {"handles", json::array()},
              {"iterations", s.iterations}};
  if (s.energy == EnergyType::SrArap) doc["sr_alpha"] = s.srAlpha;
  if (s.dimension != 0) doc["dimension"] = s.dimension;
  for (const auto& h : s.constraints.handles)
    doc["handles"].push_back({{"vertices", h.vertices},
                              {"translate", v3(h.transform.translate)},
                              {"rotate",
                               {{"axis", v3(h.transform.axis)},
                                {"degrees", h.transform.degrees},
                                {"pivot", v3(h.transform.pivot)}}}});
  return doc.dump() + "\n";
}

Result<std::filesystem::path> resolveMeshPath(const Scenario& scenario,
                                              const std::filesystem::path& scenarioPath,
                                              const std::filesystem::path& meshRoot) {
  const std::filesystem::path mesh(scenario.mesh);
  // Something that exists but is no regular file (a folder, a FIFO, a device) is named as such:
  // "not found" would be wrong, and opening a FIFO would block.
  auto notAFile = [&](const std::filesystem::path& p) -> std::optional<Error> {
    std::error_code ec;
    const auto status = std::filesystem::status(p, ec);
    if (ec || !std::filesystem::exists(status) || std::filesystem::is_regular_file(status))
      return std::nullopt;
    const char* kind = std::filesystem::is_directory(status)        ? "a folder"
                       : std::filesystem::is_fifo(status)           ? "a named pipe (FIFO)"
                       : std::filesystem::is_character_file(status) ? "a character device"
                       : std::filesystem::is_block_file(status)     ? "a block device"
                       : std::filesystem::is_socket(status)         ? "a socket"
                                                                    : "something other than a file";
    return makeError(scenarioPath.string() + ": mesh " + p.string() + " is " + kind +
                     ", not a mesh file");
  };
  if (mesh.is_absolute()) {
    if (auto bad = notAFile(mesh)) return *bad;
    std::error_code ec;
    if (std::filesystem::is_regular_file(mesh, ec)) return mesh;
    return makeError(scenarioPath.string() + ": mesh " + mesh.string() + " does not exist");
  }
  std::vector<std::filesystem::path> bases;
  if (!meshRoot.empty()) bases.push_back(meshRoot);
  const auto folder = scenarioPath.parent_path();
  bases.push_back(folder.empty() ? std::filesystem::path(".") : folder);
  bases.push_back(bases.back() / "..");
  std::string tried;
  std::optional<Error> notFile;
  for (const auto& base : bases) {
    const auto candidate = base / mesh;
    std::error_code ec;
    if (std::filesystem::is_regular_file(candidate, ec)) return candidate.lexically_normal();
    if (!notFile) notFile = notAFile(candidate);
    tried += (tried.empty() ? "" : ", ") + candidate.lexically_normal().string();
  }
  if (notFile) return *notFile;
  return makeError(scenarioPath.string() + ": mesh " + scenario.mesh + " not found (tried " +
                   tried + ")");
}

}  // namespace arap
