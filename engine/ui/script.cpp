#include "engine/ui/script.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <sstream>
#include <utility>

#include <GLFW/glfw3.h>
#include <nlohmann/json.hpp>

namespace engine::ui {

namespace {

using Json = nlohmann::json;

struct NamedKey {
  std::string_view name;
  int key;
};

constexpr std::array kNamedKeys = {
    NamedKey{"SPACE", GLFW_KEY_SPACE},
    NamedKey{"ENTER", GLFW_KEY_ENTER},
    NamedKey{"ESCAPE", GLFW_KEY_ESCAPE},
    NamedKey{"TAB", GLFW_KEY_TAB},
    NamedKey{"BACKSPACE", GLFW_KEY_BACKSPACE},
    NamedKey{"DELETE", GLFW_KEY_DELETE},
    NamedKey{"LEFT", GLFW_KEY_LEFT},
    NamedKey{"RIGHT", GLFW_KEY_RIGHT},
    NamedKey{"UP", GLFW_KEY_UP},
    NamedKey{"DOWN", GLFW_KEY_DOWN},
    NamedKey{"LEFT_SHIFT", GLFW_KEY_LEFT_SHIFT},
    NamedKey{"RIGHT_SHIFT", GLFW_KEY_RIGHT_SHIFT},
    NamedKey{"LEFT_CONTROL", GLFW_KEY_LEFT_CONTROL},
    NamedKey{"RIGHT_CONTROL", GLFW_KEY_RIGHT_CONTROL},
    NamedKey{"LEFT_ALT", GLFW_KEY_LEFT_ALT},
    NamedKey{"RIGHT_ALT", GLFW_KEY_RIGHT_ALT},
};

constexpr std::array<std::pair<std::string_view, EventType>, 9> kTypes = {{
    {"key", EventType::Key},
    {"mouse_move", EventType::MouseMove},
    {"mouse_button", EventType::MouseButton},
    {"scroll", EventType::Scroll},
    {"screenshot", EventType::Screenshot},
    {"save_mesh", EventType::SaveMesh},
    {"save_scenario", EventType::SaveScenario},
    {"converge", EventType::Converge},
    {"quit", EventType::Quit},
}};

constexpr std::array<std::pair<std::string_view, int>, 3> kButtons = {{
    {"left", GLFW_MOUSE_BUTTON_LEFT},
    {"right", GLFW_MOUSE_BUTTON_RIGHT},
    {"middle", GLFW_MOUSE_BUTTON_MIDDLE},
}};

constexpr std::array<std::pair<std::string_view, int>, 3> kActions = {{
    {"press", GLFW_PRESS},
    {"release", GLFW_RELEASE},
    {"repeat", GLFW_REPEAT},
}};

constexpr std::array<std::pair<std::string_view, int>, 3> kMods = {{
    {"shift", GLFW_MOD_SHIFT},
    {"control", GLFW_MOD_CONTROL},
    {"alt", GLFW_MOD_ALT},
}};

template <class Table, class Value>
std::string_view nameOf(const Table& table, Value value) {
  for (const auto& [name, v] : table)
    if (v == value) return name;
  return {};
}

template <class Table>
auto valueOf(const Table& table, std::string_view name)
    -> std::optional<decltype(table[0].second)> {
  for (const auto& [n, v] : table)
    if (n == name) return v;
  return std::nullopt;
}

/// Reads one event; fills `error` and returns false on a problem.
bool readEvent(const Json& j, InputEvent& e, std::string& error) {
  if (!j.is_object()) return error = "not an object", false;
  if (!j.contains("frame") || !j["frame"].is_number_integer() || j["frame"].get<int>() < 0)
    return error = "\"frame\" must be an integer ≥ 0", false;
  e.frame = j["frame"].get<int>();
  if (!j.contains("type") || !j["type"].is_string()) return error = "\"type\" missing", false;
  const auto typeName = j["type"].get<std::string>();
  auto type = valueOf(kTypes, typeName);
  if (!type) return error = "unknown type \"" + typeName + "\"", false;
  e.type = *type;
  const auto number = [&](const char* field, double& out, bool required) {
    if (!j.contains(field)) return !required;
    if (!j[field].is_number()) return false;
    out = j[field].get<double>();
    return std::isfinite(out);
  };
  if (j.contains("mods")) {
    if (!j["mods"].is_array()) return error = "\"mods\" must be a list", false;
    for (const auto& m : j["mods"]) {
      auto bit = m.is_string() ? valueOf(kMods, m.get<std::string>()) : std::nullopt;
      if (!bit) return error = "unknown mod " + m.dump(), false;
      e.mods |= *bit;
    }
  }
  const auto action = [&]() {
    if (!j.contains("action") || !j["action"].is_string())
      return error = "\"action\" missing", false;
    auto a = valueOf(kActions, j["action"].get<std::string>());
    if (!a) return error = "unknown action " + j["action"].dump(), false;
    e.action = *a;
    return true;
  };
  switch (e.type) {
    case EventType::Key: {
      auto key = j.contains("key") && j["key"].is_string()
                     ? keyFromName(j["key"].get<std::string>())
                     : std::nullopt;
      if (!key) return error = "unknown key " + (j.contains("key") ? j["key"].dump() : ""), false;
      e.key = *key;
      return action();
    }
    case EventType::MouseMove:
      if (!number("x", e.x, true) || !number("y", e.y, true))
        return error = "\"x\" and \"y\" must be numbers", false;
      return true;
    case EventType::MouseButton: {
      auto b = j.contains("button") && j["button"].is_string()
                   ? valueOf(kButtons, j["button"].get<std::string>())
                   : std::nullopt;
      if (!b) return error = "\"button\" must be left, right or middle", false;
      e.button = *b;
      return action();
    }
    case EventType::Scroll:
      if (!number("dx", e.x, false) || !number("dy", e.y, false))
        return error = "\"dx\" and \"dy\" must be numbers", false;
      return true;
    case EventType::Screenshot:
    case EventType::SaveMesh:
    case EventType::SaveScenario:
      if (!j.contains("path") || !j["path"].is_string() || j["path"].get<std::string>().empty())
        return error = "\"path\" missing", false;
      e.path = j["path"].get<std::string>();
      return true;
    case EventType::Converge: {
      double iterations = 1000;
      if (!number("iterations", iterations, false) || iterations < 1)
        return error = "\"iterations\" must be ≥ 1", false;
      e.iterations = static_cast<int>(iterations);
      if (!number("tolerance", e.tolerance, false) || e.tolerance < 0)
        return error = "\"tolerance\" must be ≥ 0", false;
      return true;
    }
    case EventType::Quit:
      return true;
  }
  return true;
}

}  // namespace

std::optional<int> keyFromName(std::string_view name) {
  if (name.size() == 1 && name[0] >= 'A' && name[0] <= 'Z') return GLFW_KEY_A + (name[0] - 'A');
  if (name.size() == 1 && name[0] >= '0' && name[0] <= '9') return GLFW_KEY_0 + (name[0] - '0');
  if (name.size() >= 2 && name[0] == 'F' && name.size() <= 3) {
    int n = 0;
    for (char c : name.substr(1)) {
      if (c < '0' || c > '9') return std::nullopt;
      n = n * 10 + (c - '0');
    }
    if (n >= 1 && n <= 12) return GLFW_KEY_F1 + (n - 1);
    return std::nullopt;
  }
  for (const auto& k : kNamedKeys)
    if (k.name == name) return k.key;
  return std::nullopt;
}

std::string keyName(int key) {
  if (key >= GLFW_KEY_A && key <= GLFW_KEY_Z) return std::string(1, char('A' + key - GLFW_KEY_A));
  if (key >= GLFW_KEY_0 && key <= GLFW_KEY_9) return std::string(1, char('0' + key - GLFW_KEY_0));
  if (key >= GLFW_KEY_F1 && key <= GLFW_KEY_F12) return "F" + std::to_string(key - GLFW_KEY_F1 + 1);
  for (const auto& k : kNamedKeys)
    if (k.key == key) return std::string(k.name);
  return {};
}

arap::Result<Script> parseScript(std::string_view json, const std::string& source) {
  Json doc = Json::parse(json, nullptr, false);
  if (doc.is_discarded() || !doc.is_object())
    return arap::makeError(source + ": not a JSON object");
  Script script;
  if (doc.contains("window")) {
    const auto& w = doc["window"];
    if (!w.is_array() || w.size() != 2 || !w[0].is_number_unsigned() ||
        !w[1].is_number_unsigned() || w[0].get<std::uint32_t>() == 0 ||
        w[1].get<std::uint32_t>() == 0)
      return arap::makeError(source + ": \"window\" must be [width, height]");
    script.width = w[0].get<std::uint32_t>();
    script.height = w[1].get<std::uint32_t>();
    script.hasWindowSize = true;
  }
  if (!doc.contains("events") || !doc["events"].is_array())
    return arap::makeError(source + ": \"events\" must be a list");
  for (std::size_t i = 0; i < doc["events"].size(); ++i) {
    InputEvent e;
    std::string error;
    if (!readEvent(doc["events"][i], e, error))
      return arap::makeError(source + ": events[" + std::to_string(i) + "]: " + error);
    script.events.push_back(std::move(e));
  }
  std::stable_sort(script.events.begin(), script.events.end(),
                   [](const InputEvent& a, const InputEvent& b) { return a.frame < b.frame; });
  return script;
}

arap::Result<Script> loadScript(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return arap::makeError(path.string() + ": cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  return parseScript(ss.str(), path.string());
}

std::string toJson(const Script& script) {
  Json events = Json::array();
  for (const auto& e : script.events) {
    Json j = {{"frame", e.frame}, {"type", std::string(nameOf(kTypes, e.type))}};
    Json mods = Json::array();
    for (const auto& [name, bit] : kMods)
      if (e.mods & bit) mods.push_back(std::string(name));
    switch (e.type) {
      case EventType::Key:
        j["key"] = keyName(e.key);
        j["action"] = std::string(nameOf(kActions, e.action));
        break;
      case EventType::MouseMove:
        j["x"] = e.x;
        j["y"] = e.y;
        break;
      case EventType::MouseButton:
        j["button"] = std::string(nameOf(kButtons, e.button));
        j["action"] = std::string(nameOf(kActions, e.action));
        break;
      case EventType::Scroll:
        j["dx"] = e.x;
        j["dy"] = e.y;
        break;
      case EventType::Screenshot:
      case EventType::SaveMesh:
      case EventType::SaveScenario:
        j["path"] = e.path;
        break;
      case EventType::Converge:
        j["iterations"] = e.iterations;
        j["tolerance"] = e.tolerance;
        break;
      case EventType::Quit:
        break;
    }
    if (!mods.empty()) j["mods"] = mods;
    events.push_back(std::move(j));
  }
  Json doc = {{"window", {script.width, script.height}}, {"events", events}};
  return doc.dump(1) + "\n";
}

}  // namespace engine::ui
