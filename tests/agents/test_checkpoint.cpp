#include <gtest/gtest.h>
#include <sys/resource.h>

#include <csignal>
#include <fstream>
#include <limits>

#include "agents/policy/agent_policy.h"
#include "agents/rl2/rl2.h"
#include "agents/trainer/checkpoint.h"
#include "core/error.h"
#include "core/files.h"
#include "core/sealed_archive.h"
#include "envs/common/evaluate.h"
#include "envs/common/registry.h"

namespace metarl {
namespace fs = std::filesystem;

namespace {
RL2Net make_net(uint64_t seed, bool gru = false) {
  torch::manual_seed(seed);
  RL2Options o;
  o.input_dim = 6;
  o.num_actions = 3;
  o.hidden_size = 16;
  o.bottleneck = 4;
  o.cell = gru ? Cell::Gru : Cell::Rnn;
  return RL2Net(o);
}
fs::path temp_path(const std::string& name) {
  return fs::temp_directory_path() / ("metarl_test_" + std::to_string(::getpid()) + "_" + name);
}
}  // namespace

TEST(Checkpoint, RoundTripGivesSameOutputsAndOptimizerState) {
  for (bool gru : {false, true}) {
    RL2Net a = make_net(1, gru);
    torch::optim::Adam opt_a(a->parameters(), torch::optim::AdamOptions(1e-3));
    const torch::Tensor x = torch::randn({5, 3, 6});
    // One step so that Adam has moment estimates to save.
    a->forward(x, a->initial_state(3)).values.sum().backward();
    opt_a.step();
    TrainingState st;
    st.update = 42;
    st.env_steps = 1234;
    st.env_rngs = {Rng(1).state(), Rng(2).state()};
    st.policy_rng = Rng(3).state();
    const fs::path p = temp_path("ckpt.pt");
    save_checkpoint(p, *a, &opt_a, st);

    RL2Net b = make_net(99, gru);
    torch::optim::Adam opt_b(b->parameters(), torch::optim::AdamOptions(1e-3));
    const TrainingState loaded = load_checkpoint(p, *b, &opt_b);
    EXPECT_EQ(loaded.update, 42);
    EXPECT_EQ(loaded.env_steps, 1234);
    EXPECT_EQ(loaded.env_rngs, st.env_rngs);
    EXPECT_EQ(loaded.policy_rng, st.policy_rng);
    const auto ya = a->forward(x, a->initial_state(3));
    const auto yb = b->forward(x, b->initial_state(3));
    EXPECT_TRUE(torch::equal(ya.logits, yb.logits));
    EXPECT_TRUE(torch::equal(ya.values, yb.values));
    // The same gradient step from the loaded optimizer gives the same parameters.
    opt_a.zero_grad();
    opt_b.zero_grad();
    ya.values.sum().backward();
    yb.values.sum().backward();
    opt_a.step();
    opt_b.step();
    for (size_t i = 0; i < a->parameters().size(); ++i)
      EXPECT_TRUE(torch::equal(a->parameters()[i], b->parameters()[i]));
    fs::remove(p);
  }
}

TEST(Checkpoint, LoadedPolicyActsIdentically) {
  RL2Net a = make_net(4);
  const fs::path p = temp_path("policy.pt");
  save_checkpoint(p, *a, nullptr, TrainingState{});
  RL2Net b = make_net(5);
  load_checkpoint(p, *b, nullptr);
  const auto task = make_task("tiger_s08");
  AgentPolicy pa(a.ptr(), "rl2", 7, "eval_actions"), pb(b.ptr(), "rl2", 7, "eval_actions");
  const EvalStats sa = evaluate(pa, *task, 200, 50, 3, "eval", false);
  const EvalStats sb = evaluate(pb, *task, 200, 50, 3, "eval", false);
  EXPECT_EQ(sa.episode_return.mean(), sb.episode_return.mean());
  EXPECT_EQ(sa.episode_length.mean(), sb.episode_length.mean());
  fs::remove(p);
}

TEST(Checkpoint, MissingCorruptOrMismatchedFilesAreClearErrors) {
  RL2Net a = make_net(1);
  EXPECT_THROW(load_checkpoint(temp_path("absent.pt"), *a, nullptr), Error);
  const fs::path bad = temp_path("corrupt.pt");
  std::ofstream(bad) << "not a checkpoint";
  try {
    load_checkpoint(bad, *a, nullptr);
    FAIL() << "corrupt checkpoint loaded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(bad.string()), std::string::npos);
  }
  // A checkpoint of another architecture.
  torch::manual_seed(0);
  RL2Options o;
  o.input_dim = 6;
  o.num_actions = 3;
  o.hidden_size = 32;
  RL2Net other(o);
  const fs::path p = temp_path("other.pt");
  save_checkpoint(p, *other, nullptr, TrainingState{});
  EXPECT_THROW(load_checkpoint(p, *a, nullptr), Error);
  fs::remove(bad);
  fs::remove(p);
}

// Checkpoints written before input embeddings existed (agent.embed_dim 0) load into the same
// shape and fail, naming the file and the cause, into a model with embeddings (and back).
TEST(Checkpoint, CheckpointsWithoutInputEmbeddingsLoadOrFailClearly) {
  RL2Net plain = make_net(1);
  const fs::path p = temp_path("plain.pt");
  save_checkpoint(p, *plain, nullptr, TrainingState{});
  RL2Net same = make_net(2);
  EXPECT_NO_THROW(load_checkpoint(p, *same, nullptr));
  EXPECT_TRUE(torch::equal(same->parameters()[0], plain->parameters()[0]));
  RL2Options o = make_net(1)->options();
  o.obs_dim = 2;
  o.action_width = 3;
  o.embed_dim = 8;
  RL2Net embedded(o);
  const fs::path q = temp_path("embedded.pt");
  save_checkpoint(q, *embedded, nullptr, TrainingState{});
  for (const auto& [file, model] : {std::pair{p, embedded.get()}, {q, plain.get()}}) {
    try {
      load_checkpoint(file, *model, nullptr);
      ADD_FAILURE() << file << " loaded into a model of the other kind";
    } catch (const Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(file.string()), std::string::npos) << what;
      EXPECT_NE(what.find("input embeddings"), std::string::npos) << what;
    }
  }
  fs::remove(p);
  fs::remove(q);
}

}  // namespace metarl

namespace metarl {

// Our seal is checked before LibTorch reads the file: a flipped byte anywhere, or a file cut
// short, is an error naming the file and the damage.
TEST(Checkpoint, DamagedSealedCheckpointsAreRefusedBeforeLibTorchReadsThem) {
  RL2Net a = make_net(1);
  const fs::path p = temp_path("sealed.pt");
  save_checkpoint(p, *a, nullptr, TrainingState{});
  const std::string bytes = read_file(p);
  EXPECT_EQ(check_sealed_archive(bytes).format, kSealedFormat);
  for (size_t at : {size_t{100}, bytes.size() / 2, bytes.size() - 200}) {
    std::string damaged = bytes;
    damaged[at] = static_cast<char>(damaged[at] ^ 0x20);
    write_file_atomic(p, damaged);
    try {
      load_checkpoint(p, *a, nullptr);
      ADD_FAILURE() << "a checkpoint damaged at byte " << at << " loaded";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
    }
  }
  write_file_atomic(p, bytes.substr(0, bytes.size() - 1000));
  EXPECT_THROW(load_checkpoint(p, *a, nullptr), Error);
  fs::remove(p);
}

// Checkpoints written before the seal (format 1) pass the structural check and load.
TEST(Checkpoint, CheckpointsBeforeTheSealStillPassTheCheck) {
  const fs::path old = fs::path(METARL_SOURCE_DIR) / "tests/data/before_packed/rl2/checkpoints/update_20.pt";
  const SealCheck check = check_sealed_archive(read_file(old));
  EXPECT_TRUE(check.ok) << check.problem;
  EXPECT_EQ(check.format, 1);
}

// Fuzzing found an unsealed checkpoint on which LibTorch's reader aborts the process
// (fuzz/libtorch_findings): the stored entries' CRC-32 now refuses it before LibTorch reads it.
TEST(Checkpoint, AnUnsealedCheckpointThatAbortsLibTorchIsRefusedFirst) {
  const fs::path bad =
      fs::path(METARL_SOURCE_DIR) / "fuzz/libtorch_findings/terminate_jit_error_report_stored_entry.pt";
  EXPECT_NE(check_sealed_archive(read_file(bad)).problem.find("is damaged (its CRC-32 does not match)"),
            std::string::npos);
  RL2Net a = make_net(1);
  EXPECT_THROW(load_checkpoint(bad, *a, nullptr), Error);
}

// A save that fails (here: the file-size limit, as a full disk) is an Error naming the file,
// not an abort; the checkpoint already there is kept and no temporary is left.
TEST(Checkpoint, AFailedSaveKeepsTheOldCheckpoint) {
  RL2Net a = make_net(1);
  const fs::path dir = temp_path("full_disk");
  fs::create_directories(dir);
  const fs::path p = dir / "update_100.pt";
  save_checkpoint(p, *a, nullptr, TrainingState{});
  const std::string before = read_file(p);
  TrainingState big;
  big.env_rngs.assign(20000, Rng(1).state());  // a larger file than the limit below
  std::signal(SIGXFSZ, SIG_IGN);
  rlimit old{};
  getrlimit(RLIMIT_FSIZE, &old);
  rlimit limit = old;
  limit.rlim_cur = before.size() + 1000;
  setrlimit(RLIMIT_FSIZE, &limit);
  std::string what;
  try {
    save_checkpoint(p, *a, nullptr, big);
  } catch (const Error& e) {
    what = e.what();
  }
  setrlimit(RLIMIT_FSIZE, &old);
  EXPECT_NE(what.find("failed writing " + p.string()), std::string::npos) << what;
  EXPECT_EQ(read_file(p), before);
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path(), p);
  fs::remove_all(dir);
}

}  // namespace metarl
