#include "core/config.h"

#include <cmath>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/files.h"

namespace metarl {
namespace {

std::vector<std::string> split_path(const std::string& path) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream ss(path);
  while (std::getline(ss, part, '.')) parts.push_back(part);
  return parts;
}

std::string type_name(FieldType t) {
  switch (t) {
    case FieldType::Bool:
      return "bool";
    case FieldType::Int:
      return "integer";
    case FieldType::Number:
      return "number";
    case FieldType::String:
      return "string";
    case FieldType::Task:
      return "task (string or object)";
  }
  return "?";
}

// The value at a dotted path, or nullptr when a section on the way or the leaf is absent.
const json* leaf_at(const json& j, const std::string& path) {
  const json* node = &j;
  for (const auto& part : split_path(path)) {
    if (!node->is_object() || !node->contains(part)) return nullptr;
    node = &(*node)[part];
  }
  return node;
}

// Sets the leaf at a dotted path, creating its sections; a section that is not an object is an error.
void set_leaf(json& j, const std::string& path, json value, const std::string& source) {
  json* node = &j;
  const auto parts = split_path(path);
  std::string at;
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    at += (at.empty() ? "" : ".") + parts[i];
    json& next = (*node)[parts[i]];
    if (next.is_null()) next = json::object();
    if (!next.is_object())
      throw Error(source + ": key '" + at + "' must be an object (a section of keys), got " + next.dump());
    node = &next;
  }
  (*node)[parts.back()] = std::move(value);
}

std::string fmt_bound(double x) {
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  std::ostringstream ss;
  ss << x;
  return ss.str();
}

}  // namespace

ConfigField number_field(std::string path, double def, double lo, double hi, std::string help, bool lo_open) {
  ConfigField f{std::move(path), FieldType::Number, def, std::move(help)};
  f.min = lo;
  f.max = hi;
  f.min_exclusive = lo_open;
  return f;
}

ConfigField integer_field(std::string path, int64_t def, double lo, double hi, std::string help) {
  ConfigField f{std::move(path), FieldType::Int, def, std::move(help)};
  f.min = lo;
  f.max = hi;
  return f;
}

ConfigField choice_field(std::string path, std::string def, std::vector<std::string> choices, std::string help) {
  ConfigField f{std::move(path), FieldType::String, def, std::move(help)};
  f.choices = std::move(choices);
  return f;
}

ConfigField string_field(std::string path, std::string def, std::string help) {
  return choice_field(std::move(path), std::move(def), {}, std::move(help));
}

ConfigField bool_field(std::string path, bool def, std::string help) {
  return ConfigField{std::move(path), FieldType::Bool, def, std::move(help)};
}

std::string ConfigField::expectation() const {
  std::ostringstream ss;
  switch (type) {
    case FieldType::Bool:
      ss << "true or false";
      break;
    case FieldType::Int:
    case FieldType::Number:
      ss << (type == FieldType::Int ? "an integer" : "a number");
      if (!std::isinf(min) || !std::isinf(max)) ss << " in " << range_text(min, max, min_exclusive, max_exclusive);
      break;
    case FieldType::String:
      if (choices.empty()) {
        ss << "a string";
      } else {
        ss << "one of";
        for (size_t i = 0; i < choices.size(); ++i) ss << (i ? ", \"" : " \"") << choices[i] << "\"";
      }
      break;
    case FieldType::Task:
      ss << "a task name such as \"tiger_s08\" or \"tiger(accuracy=0.7)\", or a task object";
      break;
  }
  return ss.str();
}

bool number_in_range(double x, double min, double max, bool min_exclusive, bool max_exclusive) {
  const bool above_min = min_exclusive ? x > min : x >= min;
  const bool below_max = max_exclusive ? x < max : x <= max;
  return above_min && below_max;  // false for NaN
}

std::string range_text(double min, double max, bool min_exclusive, bool max_exclusive) {
  return (min_exclusive ? "(" : "[") + fmt_bound(min) + ", " + fmt_bound(max) + (max_exclusive ? ")" : "]");
}

ConfigSchema::ConfigSchema(std::vector<ConfigField> fields, std::vector<ConfigAlias> aliases)
    : fields_(std::move(fields)), aliases_(std::move(aliases)) {
  for (const ConfigAlias& a : aliases_)
    if (!find(a.current) || find(a.former))
      throw Error("config schema: former name '" + a.former + "' must be no key's name and '" + a.current +
                  "' a key's");
}

const ConfigField* ConfigSchema::find(const std::string& path) const {
  for (const auto& f : fields_)
    if (f.path == path) return &f;
  return nullptr;
}

const ConfigField* ConfigSchema::find_by_any_name(const std::string& path) const {
  for (const ConfigAlias& a : aliases_)
    if (a.former == path) return find(a.current);
  return find(path);
}

// Removes the leaf at a dotted path, and each section that leaves empty (an empty section
// resolves as an absent one).
void ConfigSchema::erase_leaf(json& j, const std::string& path) const {
  const auto parts = split_path(path);
  for (size_t depth = parts.size(); depth > 0; --depth) {
    json* node = &j;
    for (size_t i = 0; i + 1 < depth; ++i) {
      if (!node->is_object() || !node->contains(parts[i])) return;
      node = &(*node)[parts[i]];
    }
    const std::string& key = parts[depth - 1];
    if (!node->is_object() || !node->contains(key)) return;
    const json& sub = (*node)[key];
    if (depth < parts.size() && (!sub.is_object() || !sub.empty())) return;
    node->erase(key);
  }
}

json ConfigSchema::with_current_names(json config, const std::string& source,
                                      std::vector<std::string>* deprecations) const {
  if (!config.is_object()) return config;  // resolve's own check names it
  for (const ConfigAlias& a : aliases_) {
    const json* old = leaf_at(config, a.former);
    if (!old) continue;
    if (leaf_at(config, a.current))
      throw Error(source + ": keys '" + a.former + "' and '" + a.current +
                  "' are one key under its former and its current name; give only '" + a.current + "'");
    ConfigField named = *find(a.current);
    named.path = a.former;
    validate_value(named, *old, source);
    json value = *old;
    erase_leaf(config, a.former);
    set_leaf(config, a.current, std::move(value), source);
    if (deprecations)
      deprecations->push_back(source + ": key '" + a.former + "' is deprecated, it is now '" + a.current +
                              "' (read as that)");
  }
  return config;
}

json ConfigSchema::with_former_names(json config) const {
  for (const ConfigAlias& a : aliases_) {
    const json* now = leaf_at(config, a.current);
    if (!now || leaf_at(config, a.former)) continue;
    json value = *now;
    erase_leaf(config, a.current);
    set_leaf(config, a.former, std::move(value), "config");
  }
  return config;
}

json ConfigSchema::defaults() const {
  json out = json::object();
  for (const auto& f : fields_)
    out[json::json_pointer("/" + [&] {
      std::string p = f.path;
      for (auto& c : p)
        if (c == '.') c = '/';
      return p;
    }())] = f.default_value;
  return out;
}

void ConfigSchema::validate_value(const ConfigField& f, const json& v, const std::string& source) const {
  auto fail = [&](const std::string& why) {
    throw Error(source + ": key '" + f.path + "' must be " + f.expectation() + ", " + why);
  };
  const std::string got = "got " + v.dump();
  switch (f.type) {
    case FieldType::Bool:
      if (!v.is_boolean()) fail(got);
      break;
    case FieldType::Int:
    case FieldType::Number: {
      if (!v.is_number()) fail(got);
      if (f.type == FieldType::Int && !v.is_number_integer()) {
        const double d = v.get<double>();
        if (d != std::floor(d)) fail(got);
      }
      const double d = v.get<double>();
      if (!number_in_range(d, f.min, f.max, f.min_exclusive, f.max_exclusive)) fail(got);
      break;
    }
    case FieldType::String:
      if (!v.is_string()) fail(got);
      if (!f.choices.empty()) {
        bool ok = false;
        for (const auto& c : f.choices) ok = ok || c == v.get<std::string>();
        if (!ok) fail(got);
      }
      break;
    case FieldType::Task:
      if (!v.is_string() && !v.is_object()) fail(got);
      break;
  }
}

void ConfigSchema::check_keys(const json& obj, const std::string& prefix, const std::string& source) const {
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    const std::string path = prefix.empty() ? it.key() : prefix + "." + it.key();
    if (const ConfigField* f = find(path)) {
      validate_value(*f, it.value(), source);
      continue;
    }
    // Not a leaf: it must be a section that holds known keys.
    std::set<std::string> known;
    bool is_section = false;
    for (const auto& f : fields_) {
      if (f.path.rfind(path + ".", 0) == 0) is_section = true;
      if (prefix.empty() ? true : f.path.rfind(prefix + ".", 0) == 0) {
        const std::string rest = prefix.empty() ? f.path : f.path.substr(prefix.size() + 1);
        known.insert(rest.substr(0, rest.find('.')));
      }
    }
    if (!is_section) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      throw Error(source + ": unknown key '" + path + "'" +
                  (prefix.empty() ? " (known top-level keys: " : " (known keys in '" + prefix + "': ") + list + ")");
    }
    if (!it.value().is_object())
      throw Error(source + ": key '" + path + "' must be an object (a section of keys), got " + it.value().dump());
    check_keys(it.value(), path, source);
  }
}

json ConfigSchema::resolve(const json& user, const std::string& source, std::vector<std::string>* deprecations) const {
  if (!user.is_object()) throw Error(source + ": a config must be a JSON object, got " + std::string(user.type_name()));
  const json current = with_current_names(user, source, deprecations);
  check_keys(current, "", source);
  json out = defaults();
  out.merge_patch(current);
  return out;
}

void ConfigSchema::apply_override(json& user, const std::string& assignment) const {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) throw Error("--set " + assignment + ": expected key.path=value");
  const std::string path = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  json value;
  check_json_depth(text, "--set " + path);
  try {
    value = json::parse(text);
  } catch (const json::exception&) {
    value = text;
    try {
      (void)value.dump();  // the JSON the value goes into must hold it: valid UTF-8
    } catch (const json::type_error&) {
      throw Error("--set " + path + ": the value is not valid UTF-8 text");
    }
  }
  apply_override(user, path, value, "--set " + assignment);
}

void ConfigSchema::apply_override(json& user, const std::string& path, const json& value,
                                  const std::string& source) const {
  const ConfigField* field = find_by_any_name(path);
  if (!field) {
    std::string list;
    for (const auto& f : fields_) list += (list.empty() ? "" : ", ") + f.path;
    throw Error(source + ": unknown key '" + path + "' (known keys: " + list + ")");
  }
  ConfigField named = *field;
  named.path = path;
  validate_value(named, value, source);
  if (!user.is_object())
    throw Error(source + ": the config it would change is not a JSON object but " + std::string(user.type_name()) +
                " (a config is an object of sections)");
  // One key under two names: the override replaces its value under either.
  for (const ConfigAlias& a : aliases_)
    if (a.current == field->path) erase_leaf(user, a.former);
  if (path != field->path) erase_leaf(user, field->path);
  set_leaf(user, path, value, source);
}

std::string ConfigSchema::markdown() const {
  std::ostringstream ss;
  ss << "| key | type | default | meaning |\n|---|---|---|---|\n";
  for (const auto& f : fields_) {
    std::string allowed = f.expectation();
    ss << "| `" << f.path << "` | " << type_name(f.type) << " | `" << f.default_value.dump() << "` | " << f.help;
    if (f.type != FieldType::Bool) ss << " Allowed: " << allowed << ".";
    ss << " |\n";
  }
  if (!aliases_.empty()) {
    ss << "\nFormer names, still read: a config, sweep file or run directory that uses one loads with the value "
          "under the current name (a line in train.log says so); giving both names is an error.\n\n"
          "| former key | now |\n|---|---|\n";
    for (const ConfigAlias& a : aliases_) ss << "| `" << a.former << "` | `" << a.current << "` |\n";
  }
  return ss.str();
}

void check_json_depth(const std::string& text, const std::string& source) {
  // nlohmann's parser and destructor recurse per level, and a path per level is kept below: a
  // few hundred kB of brackets would take minutes and gigabytes, then the stack. No config,
  // spec or result of ours nests past a handful of levels.
  int depth = 0;
  bool in_string = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\')
        ++i;
      else if (c == '"')
        in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '{' || c == '[') {
      if (++depth > kMaxJsonDepth)
        throw Error(source + ": JSON nested more than " + std::to_string(kMaxJsonDepth) + " levels deep (at byte " +
                    std::to_string(i) + "); no config or result nests so deep");
    } else if (c == '}' || c == ']') {
      --depth;
    }
  }
}

void reject_duplicate_keys(const std::string& text, const std::string& source) {
  check_json_depth(text, source);
  // JSON allows a repeated key and the parser keeps the last: a config then silently loses
  // the first value. A parse with a callback walks every object's keys.
  struct Frame {
    bool object;
    std::string path, last_key;
    std::set<std::string> keys;
  };
  std::vector<Frame> stack;
  auto child_path = [&] {
    if (stack.empty()) return std::string();
    const Frame& f = stack.back();
    if (!f.object) return f.path + "[]";
    return f.path.empty() ? f.last_key : f.path + "." + f.last_key;
  };
  json::parser_callback_t check = [&](int, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
      case json::parse_event_t::array_start:
        stack.push_back({event == json::parse_event_t::object_start, child_path(), "", {}});
        break;
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        if (!stack.empty()) stack.pop_back();
        break;
      case json::parse_event_t::key: {
        Frame& f = stack.back();
        const std::string key = parsed.get<std::string>();
        if (!f.keys.insert(key).second)
          throw Error(source + ": key '" + (f.path.empty() ? key : f.path + "." + key) +
                      "' appears twice in one object (JSON keeps only the last: remove one)");
        f.last_key = key;
        break;
      }
      case json::parse_event_t::value:
        break;
    }
    return true;
  };
  try {
    const json parsed = json::parse(text, check);  // parsed for the duplicate-key check only
    (void)parsed;
  } catch (const json::exception& e) {
    throw Error(source + ": invalid JSON: " + e.what());
  }
}

json load_json_file(const std::string& path) {
  const std::string text = read_file(path, "JSON file", kJsonMaxFileBytes);
  reject_duplicate_keys(text, path);
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    throw Error(path + ": invalid JSON: " + e.what());
  }
}

const json& json_at(const json& j, const std::string& path) {
  const json* node = &j;
  for (const auto& part : split_path(path)) {
    if (!node->is_object() || !node->contains(part)) throw Error("missing config key '" + path + "'");
    node = &(*node)[part];
  }
  return *node;
}

}  // namespace metarl
