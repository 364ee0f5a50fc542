#pragma once
// Tasks are registered by family name with typed parameters and built from a task string
// ("tiger(accuracy=0.7,horizon=30)") or the equivalent JSON object
// ({"name": "tiger", "accuracy": 0.7}). Variant ids ("tiger_s08") are registered aliases
// accepted wherever a task is named.
#include <functional>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "envs/common/env.h"

namespace metarl {

struct TaskParam {
  enum class Type { Number, Int, Bool, IntList, String };  // IntList: min/max bound each element
  std::string name;
  Type type = Type::Number;
  nlohmann::json default_value;  // null: the parameter is required
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false;
  bool max_exclusive = false;
  std::string help;
};

struct TaskFamily {
  std::string name;
  std::string help;
  std::vector<TaskParam> params;
  // Gets a complete, validated parameter object (every param present).
  std::function<std::shared_ptr<const Task>(const nlohmann::json& params)> make;
};

struct TaskVariant {
  std::string id;                       // "tiger_s08"
  std::string task_string;              // "tiger(accuracy=0.8,horizon=20)"
  std::optional<double> solved_return;  // method §1.8 threshold on the episode return
};

void register_task_family(TaskFamily family);
void register_task_variant(TaskVariant variant);
const std::vector<TaskFamily>& task_families();
const std::vector<TaskVariant>& task_variants();

// Parses "name(k=v,...)" into {"name": name, k: v, ...}; values are JSON literals.
nlohmann::json parse_task_string(const std::string& text);
// Builds a task from an id, a task string or a JSON object. Errors list what exists.
std::shared_ptr<const Task> make_task(const std::string& text);
std::shared_ptr<const Task> make_task(const nlohmann::json& value);
inline std::shared_ptr<const Task> make_task(const char* text) { return make_task(std::string(text)); }
// The canonical string of a task's parameters: "tiger(accuracy=0.8,horizon=20,stay_prob=1)".
std::string task_string(const nlohmann::json& params);
// The variant whose task equals `task` (same canonical parameters), if any.
const TaskVariant* find_variant(const Task& task);

}  // namespace metarl
