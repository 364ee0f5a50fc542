#include "envs/common/registry.h"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <sstream>

#include "core/config.h"
#include "core/error.h"
#include "envs/bandit/bandit.h"
#include "envs/cart/cart.h"
#include "envs/coin/coin.h"
#include "envs/dynbandit/dynbandit.h"
#include "envs/oracle/oracle.h"
#include "envs/pomdp/pomdp.h"
#include "envs/tiger/tiger.h"

namespace metarl {
namespace {

struct Registry {
  std::vector<TaskFamily> families;
  std::vector<TaskVariant> variants;
};

Registry& registry_storage() {
  static Registry r;
  return r;
}

// Each task folder exposes one registration function; calling them here (rather than
// from static initialisers) keeps them from being dropped by the static linker.
void ensure_builtin() {
  static std::once_flag once;
  std::call_once(once, [] {
    register_tiger_tasks();
    register_bandit_tasks();
    register_dynbandit_tasks();
    register_oracle_tasks();
    register_cart_tasks();
    register_pomdp_tasks();
    register_coin_tasks();
  });
}

std::string param_expectation(const TaskParam& p) {
  if (p.type == TaskParam::Type::Bool) return "true or false";
  if (p.type == TaskParam::Type::String) return "a non-empty string";
  if (p.type == TaskParam::Type::IntList)
    return "a non-empty list of distinct integers in " + range_text(p.min, p.max, p.min_exclusive, p.max_exclusive);
  return std::string(p.type == TaskParam::Type::Int ? "an integer" : "a number") + " in " +
         range_text(p.min, p.max, p.min_exclusive, p.max_exclusive);
}

const TaskFamily& find_family(const std::string& name) {
  ensure_builtin();
  for (const auto& f : registry_storage().families)
    if (f.name == name) return f;
  std::string list;
  for (const auto& f : registry_storage().families) list += (list.empty() ? "" : ", ") + f.name;
  for (const auto& v : registry_storage().variants) list += ", " + v.id;
  throw Error("unknown task '" + name + "' (known tasks: " + list + ")");
}

nlohmann::json complete_params(const TaskFamily& family, const nlohmann::json& given) {
  nlohmann::json out = {{"name", family.name}};
  for (auto it = given.begin(); it != given.end(); ++it) {
    if (it.key() == "name") continue;
    bool known = false;
    for (const auto& p : family.params) known = known || p.name == it.key();
    if (!known) {
      std::string list;
      for (const auto& p : family.params) list += (list.empty() ? "" : ", ") + p.name;
      throw Error("task '" + family.name + "': unknown parameter '" + it.key() + "' (parameters: " + list + ")");
    }
  }
  for (const auto& p : family.params) {
    nlohmann::json v = given.contains(p.name) ? given.at(p.name) : p.default_value;
    const std::string where = "task '" + family.name + "': parameter '" + p.name + "' must be " + param_expectation(p);
    if (v.is_null()) throw Error("task '" + family.name + "': parameter '" + p.name + "' is required (" + p.help + ")");
    if (p.type == TaskParam::Type::String) {
      if (!v.is_string() || v.get<std::string>().empty()) throw Error(where + ", got " + v.dump());
    } else if (p.type == TaskParam::Type::Bool) {
      if (!v.is_boolean()) throw Error(where + ", got " + v.dump());
    } else if (p.type == TaskParam::Type::IntList) {
      if (!v.is_array() || v.empty()) throw Error(where + ", got " + v.dump());
      std::vector<int64_t> seen;
      for (const auto& e : v) {
        if (!e.is_number_integer() ||
            !number_in_range(e.get<double>(), p.min, p.max, p.min_exclusive, p.max_exclusive) ||
            std::find(seen.begin(), seen.end(), e.get<int64_t>()) != seen.end())
          throw Error(where + ", got " + v.dump());
        seen.push_back(e.get<int64_t>());
      }
    } else {
      if (!v.is_number()) throw Error(where + ", got " + v.dump());
      const double d = v.get<double>();
      if (p.type == TaskParam::Type::Int && d != std::floor(d)) throw Error(where + ", got " + v.dump());
      if (!number_in_range(d, p.min, p.max, p.min_exclusive, p.max_exclusive)) throw Error(where + ", got " + v.dump());
      if (p.type == TaskParam::Type::Int) v = static_cast<int64_t>(d);
    }
    out[p.name] = v;
  }
  return out;
}

}  // namespace

void register_task_family(TaskFamily family) { registry_storage().families.push_back(std::move(family)); }
void register_task_variant(TaskVariant variant) { registry_storage().variants.push_back(std::move(variant)); }

const std::vector<TaskFamily>& task_families() {
  ensure_builtin();
  return registry_storage().families;
}
const std::vector<TaskVariant>& task_variants() {
  ensure_builtin();
  return registry_storage().variants;
}

nlohmann::json parse_task_string(const std::string& text_in) {
  // Task strings are ASCII: other bytes (invalid UTF-8 among them) would only fail later,
  // inside the JSON the parameters become (found by fuzzing).
  for (const char c : text_in) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x80 || (u < 0x20 && !std::isspace(u)))
      throw Error("task string: byte " + std::to_string(u) + " is not printable ASCII (expected name(key=value,...))");
  }
  std::string text;
  for (char c : text_in)
    if (!std::isspace(static_cast<unsigned char>(c))) text += c;
  const auto open = text.find('(');
  nlohmann::json out;
  if (open == std::string::npos) {
    out["name"] = text;
    return out;
  }
  if (text.back() != ')') throw Error("task string '" + text_in + "': expected name(key=value,...)");
  out["name"] = text.substr(0, open);
  const std::string body = text.substr(open + 1, text.size() - open - 2);
  // Split on commas outside brackets (list values like targets=[1,2,3]).
  std::vector<std::string> items;
  int depth = 0;
  std::string cur;
  for (char c : body) {
    if (c == '[') ++depth;
    if (c == ']') --depth;
    if (c == ',' && depth == 0) {
      items.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) items.push_back(cur);
  for (const auto& item : items) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0)
      throw Error("task string '" + text_in + "': expected key=value, got '" + item + "'");
    const std::string key = item.substr(0, eq);
    const std::string val = item.substr(eq + 1);
    if (key == "name" || out.contains(key))
      throw Error("task string '" + text_in + "': parameter '" + key + "' " +
                  (key == "name" ? "is the family's name, not a parameter" : "is given twice"));
    try {
      out[key] = nlohmann::json::parse(val);
    } catch (const nlohmann::json::exception&) {
      out[key] = val;  // a bare word; the family's parameter check reports the type
    }
  }
  return out;
}

std::shared_ptr<const Task> make_task(const std::string& text) {
  ensure_builtin();
  for (const auto& v : registry_storage().variants)
    if (v.id == text) return make_task(parse_task_string(v.task_string));
  return make_task(parse_task_string(text));
}

std::shared_ptr<const Task> make_task(const nlohmann::json& value) {
  if (value.is_string()) return make_task(value.get<std::string>());
  if (!value.is_object() || !value.contains("name") || !value.at("name").is_string())
    throw Error("a task object needs a string \"name\", got " + value.dump());
  const std::string name = value.at("name").get<std::string>();
  ensure_builtin();
  // A variant id names a family with preset parameters, which the object may override. (A
  // variant id may equal its family's name, as `bandit` does: look the family up directly.)
  nlohmann::json params = value;
  for (const auto& v : registry_storage().variants) {
    if (v.id != name) continue;
    params = parse_task_string(v.task_string);
    for (auto it = value.begin(); it != value.end(); ++it)
      if (it.key() != "name") params[it.key()] = it.value();
    break;
  }
  const TaskFamily& family = find_family(params.at("name").get<std::string>());
  return family.make(complete_params(family, params));
}

std::string task_string(const nlohmann::json& params) {
  std::string out = params.at("name").get<std::string>() + "(";
  bool first = true;
  for (auto it = params.begin(); it != params.end(); ++it) {
    if (it.key() == "name") continue;
    out += (first ? "" : ",") + it.key() + "=" + it.value().dump();
    first = false;
  }
  return out + ")";
}

const TaskVariant* find_variant(const Task& task) {
  for (const auto& v : task_variants())
    if (make_task(v.task_string)->spec().id == task.spec().id) return &v;
  return nullptr;
}

}  // namespace metarl
