#include "app/sweep/sweep.h"

#include <fcntl.h>
#include <spawn.h>
#include <spdlog/spdlog.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <map>
#include <set>
#include <thread>

#include "agents/trainer/evaluation.h"
#include "agents/trainer/run_config.h"
#include "core/error.h"
#include "core/files.h"
#include "core/resources.h"
#include "core/system.h"

extern char** environ;

namespace metarl {
namespace fs = std::filesystem;

namespace {
constexpr int kSweepFormatVersion = 1;

std::string safe_part(const std::string& s) {
  std::string out;
  for (char c : s) out += (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '_') ? c : '_';
  return out;
}

std::string value_text(const json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }

// "{name}" placeholders of `text`, in order of appearance.
std::vector<std::string> placeholders(const std::string& text) {
  std::vector<std::string> out;
  for (size_t open = text.find('{'); open != std::string::npos; open = text.find('{', open + 1)) {
    const size_t close = text.find('}', open);
    if (close == std::string::npos) break;
    out.push_back(text.substr(open + 1, close - open - 1));
  }
  return out;
}

std::string substitute(std::string text, const std::map<std::string, std::string>& values) {
  for (const auto& [k, v] : values) {
    const std::string key = "{" + k + "}";
    for (size_t at = text.find(key); at != std::string::npos; at = text.find(key, at + v.size()))
      text.replace(at, key.size(), v);
  }
  return text;
}

// A "set" value's string is filled in per run from the axes (and {sweeps}); a placeholder
// that names neither would reach the run's config as literal text. Strings nested inside a
// value get {sweeps} only.
void check_set_placeholders(const json& value, const std::vector<std::string>& axes, const std::string& where,
                            bool top_level) {
  if (value.is_structured()) {
    for (const auto& v : value) check_set_placeholders(v, axes, where, false);
    return;
  }
  if (!value.is_string()) return;
  for (const std::string& p : placeholders(value.get<std::string>())) {
    const bool axis = std::find(axes.begin(), axes.end(), p) != axes.end();
    if (p == "sweeps" || (axis && top_level)) continue;
    throw Error(where + ": placeholder {" + p + "} " +
                (axis ? "is filled in only in a top-level string value" : "is not an axis (nor {sweeps})"));
  }
}

bool is_config_key(const std::string& name) { return run_config_schema().find_by_any_name(name) != nullptr; }

template <typename T>
T get_typed(const json& obj, const std::string& key, const std::string& where, const char* expected) {
  try {
    return obj.at(key).get<T>();
  } catch (const json::exception&) {
    throw Error(where + "." + key + ": expected " + expected);
  }
}

void check_keys(const json& obj, const std::set<std::string>& known, const std::string& where) {
  if (!obj.is_object()) throw Error(where + ": expected an object");
  for (auto it = obj.begin(); it != obj.end(); ++it)
    if (!known.count(it.key())) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      throw Error(where + ": unknown key '" + it.key() + "' (known: " + list + ")");
    }
}
}  // namespace

namespace {
using ordered_json = nlohmann::ordered_json;
// One axis: its values, and for an axis of named override sets each value's overrides.
struct Axis {
  std::string name;
  std::vector<json> values;
  std::vector<json> overrides;  // empty, or one {config key: value} object per value
};
using Axes = std::vector<Axis>;

// An axis of named override sets: {"name": {config key: value, ...}, ...}, one run per name,
// for changes of several keys at once or one change at a time ("base": {} is the unchanged one).
Axis read_named_sets(const std::string& axis, const ordered_json& sets, const std::string& where) {
  if (sets.empty()) throw Error(where + ": axes." + axis + ": expected at least one named override set");
  if (is_config_key(axis))
    throw Error(where + ": axes." + axis +
                ": a config key takes a list of values; named override sets need an axis "
                "name of their own");
  Axis a{axis, {}, {}};
  for (auto it = sets.begin(); it != sets.end(); ++it) {
    if (it.key().empty() || safe_part(it.key()) != it.key())
      throw Error(where + ": axes." + axis + ": set name '" + it.key() + "': expected letters, digits, '.', '-', '_'");
    if (!it.value().is_object())
      throw Error(where + ": axes." + axis + "." + it.key() + ": expected an object of config key -> value");
    a.values.emplace_back(it.key());
    a.overrides.push_back(json::parse(it.value().dump()));
  }
  return a;
}

// "axes": each a config key or a {placeholder} of "config" with a list of values, or an axis of
// named override sets (an object), in the order written.
Axes read_axes(const ordered_json& j, const std::string& config_template, const std::string& where, SweepSpec* out) {
  SweepSpec& spec = *out;
  Axes axes;
  for (auto it = j["axes"].begin(); it != j["axes"].end(); ++it) {
    const bool templated = config_template.find("{" + it.key() + "}") != std::string::npos;
    spec.axis_names.push_back(it.key());
    if (it.value().is_object()) {
      axes.push_back(read_named_sets(it.key(), it.value(), where));
      continue;
    }
    if (!it.value().is_array() || it.value().empty())
      throw Error(where + ": axes." + it.key() +
                  ": expected a non-empty list of values (or an object of named override sets)");
    std::vector<json> values;
    for (const auto& v : it.value()) values.push_back(json::parse(v.dump()));
    if (!templated && !is_config_key(it.key()))
      throw Error(where + ": axes." + it.key() + ": neither a config key (see docs/config.md) nor a {" + it.key() +
                  "} placeholder of \"config\"");
    if (templated && is_config_key(it.key()))
      throw Error(where + ": axes." + it.key() + ": a config key cannot also be a placeholder of \"config\"");
    axes.push_back({it.key(), std::move(values), {}});
  }
  for (const std::string& p : placeholders(config_template))
    if (std::find(spec.axis_names.begin(), spec.axis_names.end(), p) == spec.axis_names.end())
      throw Error(where + ": config: placeholder {" + p + "} is not an axis");
  return axes;
}

// "set": config key -> value for every run; strings may name axes and {sweeps}.
json read_set(const ordered_json& j, const SweepSpec& spec, const std::string& where) {
  json set = json::object();
  if (j.contains("set")) {
    if (!j["set"].is_object()) throw Error(where + ": set: expected an object of config key -> value");
    for (auto it = j["set"].begin(); it != j["set"].end(); ++it) {
      if (!is_config_key(it.key()))
        throw Error(where + ": set." + it.key() + ": not a config key (see docs/config.md)");
      set[it.key()] = json::parse(it.value().dump());
      check_set_placeholders(set[it.key()], spec.axis_names, where + ": set." + it.key(), true);
    }
  }
  return set;
}

void read_eval(const ordered_json& j, const std::string& where, SweepSpec* out) {
  SweepSpec& spec = *out;
  if (j.contains("eval")) {
    const json e = json::parse(j["eval"].dump());
    check_keys(e, {"episodes", "tasks"}, where + ": eval");
    if (e.contains("episodes")) {
      if (!e["episodes"].is_number_integer() || e["episodes"].get<int64_t>() < 1)
        throw Error(where + ": eval.episodes: expected an integer >= 1");
      spec.eval_episodes = e["episodes"].get<int64_t>();
    }
    if (e.contains("tasks")) {
      if (!e["tasks"].is_object()) throw Error(where + ": eval.tasks: expected an object of label -> task string");
      for (auto it = e["tasks"].begin(); it != e["tasks"].end(); ++it) {
        if (!it.value().is_string()) throw Error(where + ": eval.tasks." + it.key() + ": expected a task string");
        spec.eval_tasks.emplace_back(it.key(), it.value().get<std::string>());
      }
    }
  }
  if (j.contains("analyse")) {
    if (!j["analyse"].is_boolean()) throw Error(where + ": analyse: expected true or false");
    spec.analyse = j["analyse"].get<bool>();
  }
}

void read_slurm(const ordered_json& j, const std::string& where, SweepSpec* out) {
  SweepSpec& spec = *out;
  if (j.contains("slurm")) {
    const json s = json::parse(j["slurm"].dump());
    const std::string w = where + ": slurm";
    check_keys(s, {"time", "mem", "partition", "cpus_per_task", "max_parallel", "extra"}, w);
    if (s.contains("time")) spec.slurm.time = get_typed<std::string>(s, "time", w, "a string such as \"04:00:00\"");
    if (s.contains("mem")) spec.slurm.mem = get_typed<std::string>(s, "mem", w, "a string such as \"4G\"");
    if (s.contains("partition")) spec.slurm.partition = get_typed<std::string>(s, "partition", w, "a string");
    if (s.contains("cpus_per_task")) spec.slurm.cpus_per_task = get_typed<int>(s, "cpus_per_task", w, "an integer");
    if (s.contains("max_parallel")) spec.slurm.max_parallel = get_typed<int>(s, "max_parallel", w, "an integer");
    if (s.contains("extra")) spec.slurm.extra = get_typed<std::vector<std::string>>(s, "extra", w, "a list of strings");
    if (spec.slurm.cpus_per_task < 1 || spec.slurm.max_parallel < 0)
      throw Error(w + ": cpus_per_task must be >= 1 and max_parallel >= 0");
  }
}

// The runs: the cartesian product of the axes, each config the base file, then "set", then
// the run's axis values, validated before any run starts.
void expand_runs(const fs::path& spec_path, const std::string& where, const std::string& config_template,
                 const Axes& axes, const json& set, SweepSpec* out) {
  SweepSpec& spec = *out;
  // The cartesian product, the last axis varying fastest.
  std::vector<size_t> index(axes.size(), 0);
  std::set<std::string> names;
  double total = 1;
  for (const Axis& a : axes) total *= static_cast<double>(a.values.size());
  Progress progress("expanding " + where + " (each run's config read and checked)", total);  // silent if short
  for (bool more = true; more;) {
    progress.update(static_cast<double>(spec.runs.size()));
    SweepRun run;
    std::map<std::string, std::string> values;
    std::vector<std::string> parts;
    run.axes = json::object();
    for (size_t a = 0; a < axes.size(); ++a) {
      const std::string& name = axes[a].name;
      const json& v = axes[a].values[index[a]];
      run.axes[name] = v;
      values[name] = value_text(v);
      parts.push_back(run_name_part(name, v));
    }
    for (size_t i = 0; i < parts.size(); ++i) run.name += (i ? "-" : "") + parts[i];
    if (!names.insert(run.name).second)
      throw Error(where + ": two runs are both named '" + run.name + "' (repeated axis values?)");
    const fs::path base = spec_path.parent_path() / substitute(config_template, values);
    run.base = base.lexically_normal().string();
    const std::string run_where = where + ", run " + run.name;
    if (!fs::exists(base)) throw Error(run_where + ": config file " + run.base + " does not exist");
    run.config = load_json_file(run.base);
    try {
      for (auto it = set.begin(); it != set.end(); ++it) {
        json v = it.value();
        if (v.is_string()) v = substitute(v.get<std::string>(), values);
        run_config_schema().apply_override(run.config, it.key(), v, "set." + it.key());
      }
      for (size_t a = 0; a < axes.size(); ++a) {
        const Axis& axis = axes[a];
        if (!axis.overrides.empty()) {
          const json& set_of = axis.overrides[index[a]];
          const std::string at = "axes." + axis.name + "." + value_text(axis.values[index[a]]) + ".";
          for (auto it = set_of.begin(); it != set_of.end(); ++it)
            run_config_schema().apply_override(run.config, it.key(), it.value(), at + it.key());
        } else if (is_config_key(axis.name)) {
          run_config_schema().apply_override(run.config, axis.name, axis.values[index[a]], "axes." + axis.name);
        }
      }
      // The sweep's evaluation size is its runs' eval.episodes: eval.json is always the
      // evaluation at the config's own size (run_evaluation names other sizes apart).
      if (spec.eval_episodes > 0)
        run_config_schema().apply_override(run.config, "eval.episodes", spec.eval_episodes, "eval.episodes");
      (void)RunConfig::from_json(run.config, run_where);  // every run's config is valid before any starts
    } catch (const Error& e) {
      throw Error(std::string(e.what()).find(run_where) == 0 ? std::string(e.what()) : run_where + ": " + e.what());
    }
    spec.runs.push_back(std::move(run));
    more = false;
    for (size_t a = axes.size(); a-- > 0;) {
      if (++index[a] < axes[a].values.size()) {
        more = true;
        break;
      }
      index[a] = 0;
    }
  }
}
}  // namespace

SweepSpec load_sweep_spec(const fs::path& spec_path) {
  // load_json_file gives the syntax errors with their line; the ordered parse keeps the
  // axes in the order written, which fixes run names and order.
  // It also refuses a repeated key.
  (void)load_json_file(spec_path.string());
  const nlohmann::ordered_json j = nlohmann::ordered_json::parse(read_file(spec_path, "sweep spec"));
  const std::string where = "sweep spec " + spec_path.string();
  if (!j.is_object()) throw Error(where + ": expected a JSON object");
  for (auto it = j.begin(); it != j.end(); ++it)
    if (!std::set<std::string>{"name", "config", "axes", "set", "eval", "analyse", "slurm", "comment"}.count(it.key()))
      throw Error(where + ": unknown key '" + it.key() +
                  "' (known: name, config, axes, set, eval, analyse, slurm, comment)");
  SweepSpec spec;
  spec.spec_path = spec_path;
  if (!j.contains("name") || !j["name"].is_string() || j["name"].get<std::string>().empty() ||
      safe_part(j["name"].get<std::string>()) != j["name"].get<std::string>())
    throw Error(where + ": name: expected a non-empty string of letters, digits, '.', '-', '_'");
  spec.name = j["name"].get<std::string>();
  if (!j.contains("config") || !j["config"].is_string())
    throw Error(where + ": config: expected a path template such as \"../{variant}/{agent}.json\"");
  const std::string config_template = j["config"].get<std::string>();
  if (!j.contains("axes") || !j["axes"].is_object() || j["axes"].empty())
    throw Error(where + ": axes: expected an object of axis name -> non-empty list of values (or named override sets)");

  const Axes axes = read_axes(j, config_template, where, &spec);
  const json set = read_set(j, spec, where);
  read_eval(j, where, &spec);
  read_slurm(j, where, &spec);
  expand_runs(spec_path, where, config_template, axes, set, &spec);
  return spec;
}

std::string run_name_part(const std::string& axis, const json& value) {
  const std::string last = axis.substr(axis.rfind('.') + 1);
  return safe_part(is_config_key(axis) ? last + value_text(value) : value_text(value));
}

json sweep_to_json(const SweepSpec& spec) {
  json j;
  j["format_version"] = kSweepFormatVersion;
  j["name"] = spec.name;
  j["spec"] = spec.spec_path.string();
  j["axes"] = spec.axis_names;
  j["eval"] = {{"episodes", spec.eval_episodes}, {"tasks", json::array()}};
  for (const auto& [label, task] : spec.eval_tasks) j["eval"]["tasks"].push_back({label, task});
  j["analyse"] = spec.analyse;
  j["slurm"] = {{"time", spec.slurm.time},
                {"mem", spec.slurm.mem},
                {"partition", spec.slurm.partition},
                {"cpus_per_task", spec.slurm.cpus_per_task},
                {"max_parallel", spec.slurm.max_parallel},
                {"extra", spec.slurm.extra}};
  j["runs"] = json::array();
  for (const auto& r : spec.runs)
    j["runs"].push_back({{"name", r.name}, {"axes", r.axes}, {"base", r.base}, {"config", r.config}});
  return j;
}

SweepSpec sweep_from_json(const json& j, const std::string& source) {
  try {
    if (j.at("format_version").get<int>() != kSweepFormatVersion)
      throw Error(source + ": sweep format version " + j.at("format_version").dump() + ", expected " +
                  std::to_string(kSweepFormatVersion));
    SweepSpec s;
    s.name = j.at("name").get<std::string>();
    s.spec_path = j.at("spec").get<std::string>();
    s.axis_names = j.at("axes").get<std::vector<std::string>>();
    s.eval_episodes = j.at("eval").at("episodes").get<int64_t>();
    for (const auto& t : j.at("eval").at("tasks"))
      s.eval_tasks.emplace_back(t.at(0).get<std::string>(), t.at(1).get<std::string>());
    s.analyse = j.at("analyse").get<bool>();
    const json& sl = j.at("slurm");
    s.slurm.time = sl.at("time").get<std::string>();
    s.slurm.mem = sl.at("mem").get<std::string>();
    s.slurm.partition = sl.at("partition").get<std::string>();
    s.slurm.cpus_per_task = sl.at("cpus_per_task").get<int>();
    s.slurm.max_parallel = sl.at("max_parallel").get<int>();
    s.slurm.extra = sl.at("extra").get<std::vector<std::string>>();
    for (const auto& r : j.at("runs"))
      s.runs.push_back(
          {r.at("name").get<std::string>(), r.at("axes"), r.at("base").get<std::string>(), r.at("config")});
    return s;
  } catch (const json::exception& e) {
    throw Error(source + ": not a sweep file (" + std::string(e.what()) + ")");
  }
}

namespace {
void replace_in_strings(json& j, const std::string& key, const std::string& value) {
  if (j.is_string()) {
    j = substitute(j.get<std::string>(), {{key, value}});
  } else if (j.is_structured()) {
    for (auto& v : j) replace_in_strings(v, key, value);
  }
}
}  // namespace

json with_current_key_names(const json& config, const std::string& source) {
  return run_config_schema().with_current_names(config, source);
}

namespace {
// Two sweep.json "runs" arrays, each run's config and config-key axes under the keys' current names.
bool same_runs(json a, json b, const std::string& source) {
  for (json* runs : {&a, &b}) {
    if (!runs->is_array()) continue;
    for (json& run : *runs) {
      if (!run.is_object()) continue;
      if (run.contains("config")) run["config"] = with_current_key_names(run["config"], source);
      if (run.contains("axes") && run["axes"].is_object()) {
        json axes = json::object();
        for (auto it = run["axes"].begin(); it != run["axes"].end(); ++it) {
          const ConfigField* key = run_config_schema().find_by_any_name(it.key());
          axes[key ? key->path : it.key()] = it.value();
        }
        run["axes"] = axes;
      }
    }
  }
  return a == b;
}
}  // namespace

void bind_sweep_dir(SweepSpec& spec, const fs::path& sweep_dir) {
  const std::string sweeps = fs::absolute(sweep_dir).lexically_normal().parent_path().string();
  for (SweepRun& run : spec.runs) replace_in_strings(run.config, "sweeps", sweeps);
}

void prepare_sweep_dir(const SweepSpec& spec, const fs::path& sweep_dir) {
  const fs::path file = sweep_dir / "sweep.json";
  const json now = sweep_to_json(spec);
  if (fs::exists(file)) {
    const json before = load_json_file(file.string());
    if (!same_runs(before.value("runs", json()), now["runs"], file.string()))
      throw Error("sweep directory " + sweep_dir.string() +
                  " holds another sweep (its runs or their configs differ from " + spec.spec_path.string() +
                  "); choose another --out");
  }
  fs::create_directories(sweep_dir / "runs");
  fs::create_directories(sweep_dir / "logs");
  write_file_atomic(file, now.dump(2) + "\n");
}

SweepSpec load_sweep_dir(const fs::path& sweep_dir) {
  const fs::path file = sweep_dir / "sweep.json";
  if (!fs::exists(file)) throw Error("sweep directory " + sweep_dir.string() + ": no sweep.json (not a sweep?)");
  return sweep_from_json(load_json_file(file.string()), file.string());
}

fs::path run_dir_of(const fs::path& sweep_dir, const SweepRun& run) { return sweep_dir / "runs" / run.name; }

const char* status_name(RunStatus s) {
  switch (s) {
    case RunStatus::Pending:
      return "pending";
    case RunStatus::Partial:
      return "partial";
    case RunStatus::Trained:
      return "trained";
    case RunStatus::Done:
      return "done";
    case RunStatus::Failed:
      return "failed";
  }
  return "?";
}

namespace {
RunStatus status_from_files(const SweepSpec& spec, const fs::path& dir) {
  if (!fs::exists(dir / "config.json")) return RunStatus::Pending;
  if (!fs::exists(dir / "checkpoints" / "final.pt") && !fs::exists(dir / kRestoredFile)) return RunStatus::Partial;
  return holds_all_results(spec, dir) ? RunStatus::Done : RunStatus::Trained;
}
}  // namespace

bool holds_all_results(const SweepSpec& spec, const fs::path& run_dir) {
  if (!fs::exists(run_dir / "eval.json")) return false;
  for (const auto& [label, task] : spec.eval_tasks)
    if (!fs::exists(run_dir / eval_file_name("final", task))) return false;
  return !spec.analyse || fs::exists(run_dir / "analysis" / "sms.json");
}

RunStatus run_status(const SweepSpec& spec, const fs::path& sweep_dir, const SweepRun& run) {
  const fs::path dir = run_dir_of(sweep_dir, run);
  const RunStatus s = status_from_files(spec, dir);
  return s != RunStatus::Done && fs::exists(dir / kFailedFile) ? RunStatus::Failed : s;
}

PoolResult run_local(const SweepSpec& spec, const fs::path& sweep_dir, int jobs, const fs::path& metarl_binary) {
  if (jobs < 1) throw Error("sweep: --jobs must be at least 1");
  PoolResult result;
  std::vector<size_t> todo;
  for (size_t i = 0; i < spec.runs.size(); ++i) {
    if (run_status(spec, sweep_dir, spec.runs[i]) == RunStatus::Done)
      ++result.skipped;
    else
      todo.push_back(i);
  }
  spdlog::info("sweep {}: {} runs, {} done already, {} to run with {} worker(s)", spec.name, spec.runs.size(),
               result.skipped, todo.size(), jobs);
  install_stop_handlers();
  std::map<pid_t, size_t> running;
  size_t next = 0;
  bool forwarded = false;
  const auto started = std::chrono::steady_clock::now();
  // "k/N done here, m/M in all, ETA ...": the rate of this pool's ended runs so far.
  auto progress = [&] {
    const int ended = result.finished + result.failed;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    const double eta = elapsed / std::max(ended, 1) * static_cast<double>(todo.size() - ended);
    return std::to_string(ended) + "/" + std::to_string(todo.size()) + " of this pool, " +
           std::to_string(result.skipped + result.finished) + "/" + std::to_string(spec.runs.size()) +
           " of the sweep done, " + std::to_string(running.size()) + " running, ETA " + format_seconds(eta);
  };
  while (next < todo.size() || !running.empty()) {
    // Start workers while there is room and no stop was asked for.
    while (!stop_requested().load() && next < todo.size() && static_cast<int>(running.size()) < jobs) {
      const SweepRun& run = spec.runs[todo[next]];
      const std::string log = (sweep_dir / "logs" / (run.name + ".log")).string();
      const std::string bin = metarl_binary.string(), dir = sweep_dir.string(), index = std::to_string(todo[next]);
      std::array<char*, 7> argv = {const_cast<char*>(bin.c_str()),
                                   const_cast<char*>("sweep-run"),
                                   const_cast<char*>("--sweep"),
                                   const_cast<char*>(dir.c_str()),
                                   const_cast<char*>("--index"),
                                   const_cast<char*>(index.c_str()),
                                   nullptr};
      posix_spawn_file_actions_t actions;
      posix_spawn_file_actions_init(&actions);
      posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
      posix_spawnattr_t attr;
      posix_spawnattr_init(&attr);
      // Its own process group: a Ctrl-C reaches the sweep only, which then stops each worker
      // exactly once (a second signal would end a worker before its checkpoint).
      posix_spawnattr_setpgroup(&attr, 0);
      posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
      pid_t pid = 0;
      const int rc = posix_spawn(&pid, bin.c_str(), &actions, &attr, argv.data(), environ);
      posix_spawn_file_actions_destroy(&actions);
      posix_spawnattr_destroy(&attr);
      if (rc != 0) throw Error("sweep: cannot start " + bin + ": " + std::strerror(rc));
      spdlog::info("start {} ({}/{}), log {}", run.name, next + 1, todo.size(), log);
      running[pid] = todo[next++];
    }
    if (stop_requested().load() && !forwarded) {
      spdlog::info("sweep: stopping {} worker(s); they checkpoint, and running the sweep again resumes them",
                   running.size());
      for (const auto& [pid, idx] : running) ::kill(pid, SIGTERM);
      forwarded = true;
    }
    if (running.empty()) break;
    int status = 0;
    // Polled: a blocking waitpid is restarted after the stop signal's handler (SA_RESTART),
    // so the stop would only be seen when some worker ends by itself.
    const pid_t done = ::waitpid(-1, &status, WNOHANG);
    if (done == 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      continue;
    }
    if (done < 0) {
      if (errno == EINTR) continue;
      throw Error(std::string("sweep: waitpid: ") + std::strerror(errno));
    }
    auto it = running.find(done);
    if (it == running.end()) continue;
    const SweepRun& run = spec.runs[it->second];
    running.erase(it);
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    if (code == 0) {
      ++result.finished;
      spdlog::info("done {} ({})", run.name, progress());
    } else if (forwarded && (code == 128 + SIGTERM || code == 128 + SIGINT)) {
      ++result.interrupted;
      spdlog::info("stopped {} (checkpointed)", run.name);
    } else {
      ++result.failed;
      spdlog::error("failed {} (exit status {}); see {} ({})", run.name, code,
                    (sweep_dir / "logs" / (run.name + ".log")).string(), progress());
    }
  }
  if (stop_requested().load()) {
    result.stop_signal = received_stop_signal();
    result.not_started = static_cast<int>(todo.size() - next);
  }
  return result;
}

int pool_exit_status(const PoolResult& r) {
  if (r.stop_signal != 0 && r.interrupted + r.not_started > 0) return 128 + r.stop_signal;
  return r.failed > 0 ? 1 : 0;
}

std::string slurm_script(const SweepSpec& spec, const fs::path& sweep_dir, const fs::path& metarl_binary,
                         const std::vector<int>& indices) {
  if (indices.empty()) throw Error("sweep: no runs to submit");
  const fs::path dir = fs::absolute(sweep_dir).lexically_normal();
  std::string array;
  for (size_t i = 0; i < indices.size(); ++i) array += (i ? "," : "") + std::to_string(indices[i]);
  if (spec.slurm.max_parallel > 0) array += "%" + std::to_string(spec.slurm.max_parallel);
  std::string s = "#!/bin/bash\n";
  s += "# metarl sweep '" + spec.name + "': one array task per run (the index into sweep.json's runs).\n";
  s += "# Written by `metarl sweep --backend slurm`; a preempted or requeued task resumes its run.\n";
  s += "#SBATCH --job-name=metarl-" + spec.name + "\n";
  s += "#SBATCH --array=" + array + "\n";
  s += "#SBATCH --cpus-per-task=" + std::to_string(spec.slurm.cpus_per_task) + "\n";
  s += "#SBATCH --mem=" + spec.slurm.mem + "\n";
  s += "#SBATCH --time=" + spec.slurm.time + "\n";
  if (!spec.slurm.partition.empty()) s += "#SBATCH --partition=" + spec.slurm.partition + "\n";
  s += "#SBATCH --output=" + (dir / "logs" / "slurm-%A_%a.out").string() + "\n";
  s += "#SBATCH --open-mode=append\n";
  s += "#SBATCH --requeue\n";
  for (const auto& e : spec.slurm.extra) s += "#SBATCH " + e + "\n";
  s += "set -euo pipefail\n";
  // exec: the worker itself receives Slurm's SIGTERM (preemption, time limit) and checkpoints.
  s += "exec " + fs::absolute(metarl_binary).lexically_normal().string() + " sweep-run --sweep " + dir.string() +
       " --index \"$SLURM_ARRAY_TASK_ID\"\n";
  return s;
}

namespace {
// Runs a shell command; returns its output (stdout and stderr) without the trailing newline.
std::string run_command(const std::string& cmd, int* status) {
  FILE* pipe = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!pipe) throw Error("sweep: cannot run `" + cmd + "`: " + std::string(std::strerror(errno)));
  std::string out;
  std::array<char, 512> buf{};
  while (std::fgets(buf.data(), buf.size(), pipe)) out += buf.data();
  const int raw = ::pclose(pipe);
  *status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}
}  // namespace

std::string submit_slurm(const fs::path& script, bool wait) {
  const std::string cmd = "sbatch --parsable '" + script.string() + "'";
  int status = 0;
  std::string job = run_command(cmd, &status);
  if (status != 0) throw Error("sweep: `" + cmd + "` failed (exit status " + std::to_string(status) + "): " + job);
  job = job.substr(0, job.find(';'));  // "<id>;<cluster>" on multi-cluster setups
  // Polled here rather than with `sbatch --wait`, whose polling interval grows to half a minute.
  while (wait) {
    const std::string q = run_command("squeue -h -j " + job + " -o %i", &status);
    if (status != 0) throw Error("sweep: squeue failed while waiting for job " + job + ": " + q);
    if (q.empty()) break;
    std::this_thread::sleep_for(std::chrono::seconds(1));
  }
  return job;
}

}  // namespace metarl
