#pragma once
// Configs are JSON, validated against a schema: every key path has a type, a default, a
// documented meaning and (for numbers) an allowed range. Defaults live only in the schema;
// `resolve` merges a user's file over them and names the file and key path in every error.
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace metarl {

using json = nlohmann::json;

enum class FieldType { Bool, Int, Number, String, Task };

struct ConfigField {
  std::string path;  // dotted key path, e.g. "train.lr"
  FieldType type;
  json default_value;
  std::string help;
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false;
  bool max_exclusive = false;
  std::vector<std::string> choices;  // for strings; empty means any

  // "an integer in [1, inf)", "a number in (0, 1]", "one of \"rnn\", \"gru\"", ...
  std::string expectation() const;
};

// Field builders, so that each component declares its keys in one line each.
ConfigField number_field(std::string path, double def, double lo, double hi, std::string help, bool lo_open = false);
ConfigField integer_field(std::string path, int64_t def, double lo, double hi, std::string help);
ConfigField choice_field(std::string path, std::string def, std::vector<std::string> choices, std::string help);
ConfigField string_field(std::string path, std::string def, std::string help);
ConfigField bool_field(std::string path, bool def, std::string help);

// A key's former name. Configs, sweep files and run directories written with it keep loading:
// the value moves to the current name (both given is an error).
struct ConfigAlias {
  std::string former, current;  // dotted key paths
};

class ConfigSchema {
 public:
  explicit ConfigSchema(std::vector<ConfigField> fields, std::vector<ConfigAlias> aliases = {});

  json defaults() const;
  // Merges `user` over the defaults. `source` names where `user` came from (a file path)
  // for error messages. Throws metarl::Error on unknown keys, wrong types, bad values. Former
  // key names are mapped to the current ones first; `deprecations` (if given) gets a line for
  // each one found.
  json resolve(const json& user, const std::string& source, std::vector<std::string>* deprecations = nullptr) const;
  // `config` with every former key name moved to its current one, its value checked there.
  // Throws Error naming `source` when a former and its current name are both given.
  json with_current_names(json config, const std::string& source,
                          std::vector<std::string>* deprecations = nullptr) const;
  // The reverse (current names back to the former ones): what a config was called before.
  json with_former_names(json config) const;
  // Applies "key.path=value" (value parsed as JSON, else taken as a string) to `user`,
  // checked against the key's type and range at once; errors name the --set. A former name
  // is accepted (and replaces the value under either name; resolve then maps it).
  void apply_override(json& user, const std::string& assignment) const;
  // The same with the value as JSON (a sweep's "set" and axes); errors name `source`.
  void apply_override(json& user, const std::string& path, const json& value, const std::string& source) const;
  const std::vector<ConfigField>& fields() const { return fields_; }
  const ConfigField* find(const std::string& path) const;
  // The field under its current or a former name.
  const ConfigField* find_by_any_name(const std::string& path) const;
  const std::vector<ConfigAlias>& aliases() const { return aliases_; }
  // A Markdown table of every key (path, type, default, meaning), then one of the former names.
  std::string markdown() const;

 private:
  void validate_value(const ConfigField& f, const json& v, const std::string& source) const;
  void check_keys(const json& obj, const std::string& prefix, const std::string& source) const;
  void erase_leaf(json& j, const std::string& path) const;
  std::vector<ConfigField> fields_;
  std::vector<ConfigAlias> aliases_;
};

// Numeric ranges, shared by config keys and task parameters.
bool number_in_range(double x, double min, double max, bool min_exclusive, bool max_exclusive);
// "[1, inf)", "(0.5, 1]"
std::string range_text(double min, double max, bool min_exclusive, bool max_exclusive);

// Reads and parses a JSON file; errors name the file (and the line of a syntax error). A file
// that is not regular, past kJsonMaxFileBytes or nested past kMaxJsonDepth is refused.
constexpr uintmax_t kJsonMaxFileBytes = 256ull << 20;
constexpr int kMaxJsonDepth = 64;
json load_json_file(const std::string& path);
// Throws Error (naming `source`) when `text` nests objects and arrays past kMaxJsonDepth.
void check_json_depth(const std::string& text, const std::string& source);
// Throws Error (naming `source` and the key path) when an object repeats a key, which JSON
// parsers accept by keeping the last value.
void reject_duplicate_keys(const std::string& text, const std::string& source);

// json_at(j, "a.b.c"): the value at a dotted path (throws metarl::Error if absent).
const json& json_at(const json& j, const std::string& path);

}  // namespace metarl
