#include "agents/trainer/checkpoint.h"

#include <sstream>

#include "core/error.h"
#include "core/files.h"
#include "core/sealed_archive.h"

namespace metarl {
namespace {
// 1: before the seal (no run config inside); 2: sealed, with the run's resolved config.
constexpr int64_t kFormatVersion = kSealedFormat;

std::string first_line(const c10::Error& e) {
  const std::string what = e.what_without_backtrace();
  return what.substr(0, what.find('\n'));
}

// The file's bytes, checked by our own seal (or, for format 1, the zip directory) before
// LibTorch reads any of them.
std::string read_checked(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error("checkpoint " + path.string() + ": no such file");
  if (!std::filesystem::is_regular_file(path, ec)) throw Error("checkpoint " + path.string() + ": not a regular file");
  std::string bytes = read_file(path, "checkpoint");
  const SealCheck check = check_sealed_archive(bytes);
  if (!check.ok) throw Error("checkpoint " + path.string() + ": unreadable: " + check.problem);
  return bytes;
}

torch::Tensor pack_states(const std::vector<Rng::State>& states) {
  torch::Tensor t = torch::empty({static_cast<int64_t>(states.size()), 4}, torch::kInt64);
  auto* p = t.data_ptr<int64_t>();
  for (size_t i = 0; i < states.size(); ++i)
    for (int k = 0; k < 4; ++k) p[i * 4 + k] = static_cast<int64_t>(states[i][k]);
  return t;
}

std::vector<Rng::State> unpack_states(const torch::Tensor& t) {
  std::vector<Rng::State> out(static_cast<size_t>(t.size(0)));
  const torch::Tensor c = t.contiguous();
  const auto* p = c.data_ptr<int64_t>();
  for (size_t i = 0; i < out.size(); ++i)
    for (int k = 0; k < 4; ++k) out[i][k] = static_cast<uint64_t>(p[i * 4 + k]);
  return out;
}
}  // namespace

void save_checkpoint(const std::filesystem::path& path, torch::nn::Module& model, Optimizers optimizers,
                     const TrainingState& state) {
  torch::serialize::OutputArchive archive;
  archive.write("format_version", torch::tensor(kFormatVersion));
  archive.write("run_config", c10::IValue(state.run_config));
  archive.write("config_digest", c10::IValue(state.config_digest));
  torch::serialize::OutputArchive model_archive;
  model.save(model_archive);
  archive.write("model", model_archive);
  for (const auto& [key, optimizer] : {std::pair{"optimizer", optimizers.policy}, {"vae_optimizer", optimizers.vae}}) {
    if (!optimizer) continue;
    torch::serialize::OutputArchive opt_archive;
    optimizer->save(opt_archive);
    archive.write(key, opt_archive);
  }
  archive.write("update", torch::tensor(state.update));
  archive.write("env_steps", torch::tensor(state.env_steps));
  archive.write("env_rngs", pack_states(state.env_rngs));
  archive.write("policy_rng", pack_states({state.policy_rng}));
  archive.write("vae_rng", pack_states({state.vae_rng}));
  torch::Tensor stats = torch::empty({static_cast<int64_t>(state.interval_stats.size()), 3}, torch::kFloat64);
  for (size_t i = 0; i < state.interval_stats.size(); ++i) {
    const RunningStats& r = state.interval_stats[i];
    stats[static_cast<int64_t>(i)][0] = static_cast<double>(r.count());
    stats[static_cast<int64_t>(i)][1] = r.mean();
    stats[static_cast<int64_t>(i)][2] = r.m2();
  }
  archive.write("interval_stats", stats);
  archive.write("timing", torch::tensor({state.wall_seconds, state.last_row_wall_seconds, state.last_logged_return},
                                        torch::kFloat64));
  archive.write("last_row_env_steps", torch::tensor(state.last_row_env_steps));
  if (state.return_stats) {
    const RunningStats& r = *state.return_stats;
    archive.write("return_stats", torch::tensor({static_cast<double>(r.count()), r.mean(), r.m2()}, torch::kFloat64));
  }
  if (state.buffer) {
    archive.write("buffer_inputs", state.buffer->inputs);
    archive.write("buffer_lengths", state.buffer->lengths);
    archive.write("buffer_cursor", torch::tensor({state.buffer->size, state.buffer->next}, torch::kInt64));
  }
  std::ostringstream bytes;
  try {
    archive.save_to(bytes);
  } catch (const c10::Error& e) {
    throw Error("cannot write checkpoint " + path.string() + ": " + first_line(e));
  }
  write_file_atomic(path, seal_archive(std::move(bytes).str()));
}

TrainingState load_checkpoint(const std::filesystem::path& path, torch::nn::Module& model, Optimizers optimizers) {
  const std::string bytes = read_checked(path);
  TrainingState state;
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(bytes.data(), bytes.size());
    torch::Tensor version;
    archive.read("format_version", version);
    const int64_t v = version.item<int64_t>();
    if (v != 1 && v != kFormatVersion)
      throw Error("checkpoint " + path.string() + ": format version " + std::to_string(v) +
                  ", this metarl reads 1 to " + std::to_string(kFormatVersion));
    if (c10::IValue config; archive.try_read("run_config", config) && config.isString())
      state.run_config = config.toStringRef();
    if (c10::IValue digest; archive.try_read("config_digest", digest) && digest.isString())
      state.config_digest = digest.toStringRef();
    torch::serialize::InputArchive model_archive;
    archive.read("model", model_archive);
    // InputArchive::read resizes tensors to what the file holds, so a checkpoint of another
    // architecture would load "successfully": compare every shape explicitly.
    std::vector<std::pair<std::string, std::vector<int64_t>>> shapes;
    for (const auto& p : model.named_parameters()) shapes.emplace_back(p.key(), p.value().sizes().vec());
    // Input embeddings (agent.embed_dim) came later than the first checkpoints: say so plainly.
    torch::serialize::InputArchive embedding;
    const bool model_embeds = model.named_children().contains("embedding");
    if (model_embeds != model_archive.try_read("embedding", embedding))
      throw Error("checkpoint " + path.string() + (model_embeds ? ": holds no" : ": holds") +
                  " input embeddings, this run's model " + (model_embeds ? "has" : "has none") +
                  " (agent.embed_dim: checkpoints written before it existed have none; a run directory's own "
                  "config.json says what its checkpoints were written with)");
    model.load(model_archive);
    const auto loaded = model.named_parameters();
    for (const auto& [name, shape] : shapes) {
      if (!loaded.contains(name) || loaded[name].sizes().vec() != shape)
        throw Error("checkpoint " + path.string() + ": parameter '" + name +
                    "' has another shape than this run's model (written for another architecture?)");
    }
    for (const auto& [key, optimizer] :
         {std::pair{"optimizer", optimizers.policy}, {"vae_optimizer", optimizers.vae}}) {
      if (!optimizer) continue;
      torch::serialize::InputArchive opt_archive;
      if (!archive.try_read(key, opt_archive))
        throw Error("checkpoint " + path.string() + ": holds no '" + key + "' (written for another agent kind?)");
      optimizer->load(opt_archive);
    }
    torch::Tensor t;
    archive.read("update", t);
    state.update = t.item<int64_t>();
    archive.read("env_steps", t);
    state.env_steps = t.item<int64_t>();
    archive.read("env_rngs", t);
    state.env_rngs = unpack_states(t);
    archive.read("policy_rng", t);
    state.policy_rng = unpack_states(t).at(0);
    if (archive.try_read("vae_rng", t)) state.vae_rng = unpack_states(t).at(0);
    // A fresh tensor for each read: reading into a defined tensor keeps its dtype and
    // reinterprets the bytes.
    if (torch::Tensor stats; archive.try_read("interval_stats", stats)) {
      if (stats.dim() != 2 || stats.size(1) != 3)
        throw Error("checkpoint " + path.string() + ": 'interval_stats' is not a [k, 3] table (corrupt?)");
      const torch::Tensor c = stats.to(torch::kFloat64).contiguous();
      const double* p = c.data_ptr<double>();
      for (int64_t i = 0; i < c.size(0); ++i)
        state.interval_stats.push_back(
            RunningStats::from_parts(static_cast<int64_t>(p[i * 3]), p[i * 3 + 1], p[i * 3 + 2]));
    }
    if (torch::Tensor timing; archive.try_read("timing", timing)) {
      if (timing.numel() != 3)
        throw Error("checkpoint " + path.string() + ": 'timing' holds " + std::to_string(timing.numel()) +
                    " values, expected 3 (corrupt?)");
      const torch::Tensor c = timing.to(torch::kFloat64).contiguous();
      state.wall_seconds = c.data_ptr<double>()[0];
      state.last_row_wall_seconds = c.data_ptr<double>()[1];
      state.last_logged_return = c.data_ptr<double>()[2];
    }
    if (torch::Tensor steps; archive.try_read("last_row_env_steps", steps))
      state.last_row_env_steps = steps.item<int64_t>();
    if (torch::Tensor r; archive.try_read("return_stats", r)) {
      if (r.numel() != 3) throw Error("checkpoint " + path.string() + ": 'return_stats' is corrupt");
      const torch::Tensor c = r.to(torch::kFloat64).contiguous();
      const double* p = c.data_ptr<double>();
      state.return_stats = RunningStats::from_parts(static_cast<int64_t>(p[0]), p[1], p[2]);
    }
    if (torch::Tensor cursor; archive.try_read("buffer_cursor", cursor)) {
      if (cursor.numel() != 2) throw Error("checkpoint " + path.string() + ": 'buffer_cursor' is corrupt");
      EpisodeBuffer::State b;
      b.size = cursor[0].item<int64_t>();
      b.next = cursor[1].item<int64_t>();
      archive.read("buffer_inputs", b.inputs);
      archive.read("buffer_lengths", b.lengths);
      state.buffer = b;
    }
  } catch (const c10::Error& e) {
    throw Error("checkpoint " + path.string() +
                ": cannot load (corrupt, or written for another model): " + first_line(e));
  }
  return state;
}

void require_checkpoint_of(const std::filesystem::path& path, const TrainingState& state,
                           const nlohmann::json& resolved, torch::nn::Module& model) {
  if (!state.run_config.empty()) {
    const nlohmann::json written = nlohmann::json::parse(state.run_config, nullptr, false);
    if (written.is_discarded() || !written.is_object())
      throw Error("checkpoint " + path.string() + ": its recorded run config is not JSON (corrupt?)");
    auto describe = [](const nlohmann::json& c) {
      return c.value("task", nlohmann::json()).dump() + " (agent " +
             c.value("agent", nlohmann::json::object()).value("kind", std::string("?")) + ")";
    };
    for (const char* key : {"task", "agent"})
      if (written.value(key, nlohmann::json()) != resolved.value(key, nlohmann::json()))
        throw Error("checkpoint " + path.string() + ": written by a run of " + describe(written) + ", this run is " +
                    describe(resolved) + " (its '" + key +
                    "' differs): evaluate a checkpoint from its own run directory; --task evaluates on another task");
  }
  for (const auto& p : model.named_parameters())
    if (!torch::isfinite(p.value()).all().item<bool>())
      throw Error("checkpoint " + path.string() + ": parameter '" + p.key() +
                  "' is not finite (the run diverged): nothing to evaluate");
}

int64_t checkpoint_update(const std::filesystem::path& path) {
  const std::string bytes = read_checked(path);
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(bytes.data(), bytes.size());
    torch::Tensor t;
    archive.read("update", t);
    return t.item<int64_t>();
  } catch (const c10::Error& e) {
    throw Error("checkpoint " + path.string() + ": cannot read (corrupt?): " + first_line(e));
  }
}

std::pair<std::string, std::string> checkpoint_config(const std::filesystem::path& path) {
  const std::string bytes = read_checked(path);
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(bytes.data(), bytes.size());
    std::pair<std::string, std::string> out;
    if (c10::IValue v; archive.try_read("run_config", v) && v.isString()) out.first = v.toStringRef();
    if (c10::IValue v; archive.try_read("config_digest", v) && v.isString()) out.second = v.toStringRef();
    return out;
  } catch (const c10::Error& e) {
    throw Error("checkpoint " + path.string() + ": cannot read (corrupt?): " + first_line(e));
  }
}

}  // namespace metarl
