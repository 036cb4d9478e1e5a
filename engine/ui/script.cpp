#include "engine/ui/script.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include <nlohmann/json.hpp>
#include "arap/file_io.hpp"
#include "engine/ui/keys.hpp"

namespace engine::ui {

namespace {

using Json = nlohmann::json;

// A bad value in a message: a string quoted and cut at 40 bytes, anything else by its type, so
// that a message never repeats a huge or deeply nested value.
std::string shown(const Json& value) {
  if (!value.is_string()) return std::string("a value of type ") + value.type_name();
  const auto& text = value.get_ref<const std::string&>();
  const std::string cut = text.size() > 40 ? text.substr(0, 40) + "..." : text;
  return Json(cut).dump(-1, ' ', false, Json::error_handler_t::replace);
}

struct NamedKey {
  std::string_view name;
  int key;
};

constexpr std::array kNamedKeys = {
    NamedKey{"SPACE", kKeySpace},
    NamedKey{"ENTER", kKeyEnter},
    NamedKey{"ESCAPE", kKeyEscape},
    NamedKey{"TAB", kKeyTab},
    NamedKey{"BACKSPACE", kKeyBackspace},
    NamedKey{"SLASH", kKeySlash},
    NamedKey{"LEFT_BRACKET", kKeyLeftBracket},
    NamedKey{"RIGHT_BRACKET", kKeyRightBracket},
    NamedKey{"HOME", kKeyHome},
    NamedKey{"END", kKeyEnd},
    NamedKey{"DELETE", kKeyDelete},
    NamedKey{"LEFT", kKeyLeft},
    NamedKey{"RIGHT", kKeyRight},
    NamedKey{"UP", kKeyUp},
    NamedKey{"DOWN", kKeyDown},
    NamedKey{"LEFT_SHIFT", kKeyLeftShift},
    NamedKey{"RIGHT_SHIFT", kKeyRightShift},
    NamedKey{"LEFT_CONTROL", kKeyLeftControl},
    NamedKey{"RIGHT_CONTROL", kKeyRightControl},
    NamedKey{"LEFT_ALT", kKeyLeftAlt},
    NamedKey{"RIGHT_ALT", kKeyRightAlt},
};

constexpr std::array<std::pair<std::string_view, EventType>, 11> kTypes = {{
    {"key", EventType::Key},
    {"mouse_move", EventType::MouseMove},
    {"mouse_button", EventType::MouseButton},
    {"scroll", EventType::Scroll},
    {"screenshot", EventType::Screenshot},
    {"save_mesh", EventType::SaveMesh},
    {"save_scenario", EventType::SaveScenario},
    {"converge", EventType::Converge},
    {"text", EventType::Text},
    {"drop", EventType::Drop},
    {"quit", EventType::Quit},
}};

constexpr std::array<std::pair<std::string_view, int>, 3> kButtons = {{
    {"left", kMouseLeft},
    {"right", kMouseRight},
    {"middle", kMouseMiddle},
}};

constexpr std::array<std::pair<std::string_view, int>, 3> kActions = {{
    {"press", kPress},
    {"release", kRelease},
    {"repeat", kRepeat},
}};

constexpr std::array<std::pair<std::string_view, int>, 3> kMods = {{
    {"shift", kModShift},
    {"control", kModControl},
    {"alt", kModAlt},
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
  if (!type) return error = "unknown type " + shown(j["type"]), false;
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
      if (!bit) return error = "unknown mod " + shown(m), false;
      e.mods |= *bit;
    }
  }
  const auto action = [&]() {
    if (!j.contains("action") || !j["action"].is_string())
      return error = "\"action\" missing", false;
    auto a = valueOf(kActions, j["action"].get<std::string>());
    if (!a) return error = "unknown action " + shown(j["action"]), false;
    e.action = *a;
    return true;
  };
  switch (e.type) {
    case EventType::Key: {
      auto key = j.contains("key") && j["key"].is_string()
                     ? keyFromName(j["key"].get<std::string>())
                     : std::nullopt;
      if (!key) return error = "unknown key " + (j.contains("key") ? shown(j["key"]) : ""), false;
      e.key = *key;
      return action();
    }
    case EventType::MouseMove:
      if (j.contains("widget")) {
        if (!j["widget"].is_string() || j["widget"].get<std::string>().empty())
          return error = "\"widget\" must be a widget's label", false;
        e.widget = j["widget"].get<std::string>();
        // With a widget, x and y (optional) are an offset from its middle.
        if (!number("x", e.x, false) || !number("y", e.y, false))
          return error = "\"x\" and \"y\" must be numbers", false;
        return true;
      }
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
    case EventType::Text:
      if (!j.contains("text") || !j["text"].is_string())
        return error = "\"text\" must be a string", false;
      e.text = j["text"].get<std::string>();
      return true;
    case EventType::Screenshot:
    case EventType::SaveMesh:
    case EventType::SaveScenario:
    case EventType::Drop:
      if (!j.contains("path") || !j["path"].is_string() || j["path"].get<std::string>().empty())
        return error = "\"path\" missing", false;
      e.path = j["path"].get<std::string>();
      return true;
    case EventType::Converge: {
      double iterations = 1000;
      // Bounded so that the count fits an int (a fuzzer's 1e110 did not).
      if (!number("iterations", iterations, false) || !(iterations >= 1 && iterations <= 1e9))
        return error = "\"iterations\" must be from 1 to 1e9", false;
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
  if (name.size() == 1 && name[0] >= 'A' && name[0] <= 'Z') return kKeyA + (name[0] - 'A');
  if (name.size() == 1 && name[0] >= '0' && name[0] <= '9') return kKey0 + (name[0] - '0');
  if (name.size() >= 2 && name[0] == 'F' && name.size() <= 3) {
    int n = 0;
    for (char c : name.substr(1)) {
      if (c < '0' || c > '9') return std::nullopt;
      n = n * 10 + (c - '0');
    }
    if (n >= 1 && n <= 12) return kKeyF1 + (n - 1);
    return std::nullopt;
  }
  for (const auto& k : kNamedKeys)
    if (k.name == name) return k.key;
  return std::nullopt;
}

std::string keyName(int key) {
  if (key >= kKeyA && key <= kKeyZ) return std::string(1, char('A' + key - kKeyA));
  if (key >= kKey0 && key <= kKey9) return std::string(1, char('0' + key - kKey0));
  if (key >= kKeyF1 && key <= kKeyF12) return "F" + std::to_string(key - kKeyF1 + 1);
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
  // A folder, FIFO or device is refused without blocking; a script is text of bounded size.
  auto text = arap::readRegularFile(path, arap::kMaxScenarioBytes);
  if (!text) return text.error();
  return parseScript(*text, path.string());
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
        if (!e.widget.empty()) {
          j["widget"] = e.widget;
          if (e.x != 0 || e.y != 0) j["x"] = e.x, j["y"] = e.y;
          break;
        }
        j["x"] = e.x;
        j["y"] = e.y;
        break;
      case EventType::Text:
        j["text"] = e.text;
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
      case EventType::Drop:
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
