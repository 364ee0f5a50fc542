#include <gtest/gtest.h>

#include <limits>

#include "core/error.h"
#include "envs/common/registry.h"
#include "envs/common/vec_env.h"

namespace metarl {

TEST(VecEnv, InputRowsHoldObservationPreviousActionAndReward) {
  const auto task = make_task("tiger_s08");
  VecEnv vec(*task, 4, 1, "train");
  ASSERT_EQ(vec.input_dim(), 2 + 3 + 1);
  vec.reset_all();
  for (int k = 0; k < 4 * vec.input_dim(); ++k) EXPECT_EQ(vec.inputs()[k], 0.0F);
  const int actions[4] = {2, 2, 0, 1};
  ActionBatch batch = vec.make_actions();
  batch.index.assign(actions, actions + 4);
  vec.step(batch);
  for (int i = 0; i < 4; ++i) {
    const float* row = vec.inputs() + i * vec.input_dim();
    EXPECT_EQ(row[2 + actions[i]], 1.0F);
    EXPECT_EQ(row[5], vec.rewards()[i]);
    if (actions[i] == 2) {
      EXPECT_EQ(row[0] + row[1], 1.0F);  // heard exactly one side
      EXPECT_EQ(row[5], -1.0F);
      EXPECT_TRUE(vec.active()[i]);
    } else {
      EXPECT_EQ(row[0] + row[1], 0.0F);
      EXPECT_TRUE(vec.terminated()[i]);
      EXPECT_FALSE(vec.active()[i]);
    }
  }
  EXPECT_EQ(vec.num_active(), 2);
}

// check_action at the env boundary: an index out of range or a non-finite box value is
// refused, naming the env, before any env steps.
TEST(VecEnv, ActionsOutsideTheSpaceAreRefusedBeforeAnyEnvSteps) {
  const auto cart = make_task("cart");
  VecEnv vec(*cart, 3, 1, "train");
  vec.reset_all();
  ActionBatch batch = vec.make_actions();
  batch.values = {0.1F, std::numeric_limits<float>::quiet_NaN(), 0.3F};
  try {
    vec.step(batch);
    ADD_FAILURE() << "a NaN velocity was stepped";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("env 1's action has a non-finite value"), std::string::npos) << e.what();
  }
  EXPECT_EQ(vec.t(), 0);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(vec.episode_length(i), 0) << "env " << i << " was stepped";
  batch.values[1] = std::numeric_limits<float>::infinity();
  EXPECT_THROW(vec.step(batch), Error);
  batch.values[1] = 0.2F;
  vec.step(batch);
  EXPECT_EQ(vec.t(), 1);
  const auto tiger = make_task("tiger_s08");
  VecEnv doors(*tiger, 2, 1, "train");
  doors.reset_all();
  ActionBatch a = doors.make_actions();
  a.index = {2, 3};
  EXPECT_THROW(doors.step(a), Error);
  EXPECT_EQ(doors.episode_length(0), 0);
}

TEST(VecEnv, FinishedEnvsAreNotStepped) {
  const auto task = make_task("tiger_s08");
  VecEnv vec(*task, 2, 1, "train");
  vec.reset_all();
  ActionBatch batch = vec.make_actions();
  batch.index = {0, 2};
  vec.step(batch);
  const double ret0 = vec.episode_return(0);
  batch.index = {2, 2};
  for (int k = 0; k < 19; ++k) vec.step(batch);
  EXPECT_EQ(vec.episode_length(0), 1);
  EXPECT_EQ(vec.episode_return(0), ret0);
  EXPECT_EQ(vec.episode_length(1), 20);
  EXPECT_TRUE(vec.terminated()[1]);  // the horizon ends the episode (method §3.4)
  EXPECT_FALSE(vec.truncated()[1]);
  EXPECT_EQ(vec.num_active(), 0);
  EXPECT_DOUBLE_EQ(vec.episode_return(1), -20.0);
}

TEST(VecEnv, EnvStreamsDependOnSeedAndIndex) {
  const auto task = make_task("tiger_s08");
  auto first_hidden = [&](uint64_t seed, const std::string& stream) {
    VecEnv vec(*task, 64, seed, stream);
    vec.reset_all();
    std::vector<double> h;
    for (int i = 0; i < vec.size(); ++i) h.push_back(vec.env(i).hidden_state()(0));
    return h;
  };
  EXPECT_EQ(first_hidden(1, "train"), first_hidden(1, "train"));
  EXPECT_NE(first_hidden(1, "train"), first_hidden(2, "train"));
  EXPECT_NE(first_hidden(1, "train"), first_hidden(1, "eval"));
}

}  // namespace metarl
