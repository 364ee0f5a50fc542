"""The Python module `metarl` against the CLI and the C++ network (run by ctest, test python.module).

Environment (set by tests/CMakeLists.txt): PYTHONPATH holds the built module; METARL_CLI is the
metarl binary, METARL_POLICY_TRACE the C++ forward of tests/python/policy_trace.cpp and
METARL_SOURCE_DIR the repository.
"""
import json
import math
import os
import subprocess
import tempfile
import unittest

import numpy as np

import metarl

CLI = os.environ["METARL_CLI"]
TRACE = os.environ["METARL_POLICY_TRACE"]
SRC = os.environ["METARL_SOURCE_DIR"]


def without_timings(value):
    """A bayes report without its solve times (the only fields that differ between two runs)."""
    if isinstance(value, dict):
        return {k: without_timings(v) for k, v in value.items() if k != "seconds"}
    if isinstance(value, list):
        return [without_timings(v) for v in value]
    return value


class Envs(unittest.TestCase):
    def test_reset_and_step_have_gymnasiums_shape(self):
        env = metarl.make("tiger_s08")
        self.assertEqual(env.spec["horizon"], 20)
        obs, info = env.reset(seed=3)
        self.assertEqual(obs.dtype, np.float32)
        self.assertEqual(obs.shape, (2,))
        self.assertEqual(info["t"], 0)
        listen = env.spec["action_names"].index("listen")
        steps = 0
        terminated = truncated = False
        while not (terminated or truncated):
            obs, reward, terminated, truncated, info = env.step(listen)
            steps += 1
            self.assertEqual(reward, -1.0)
            self.assertEqual(float(obs.sum()), 1.0)  # a listen always hears one door
        self.assertEqual(steps, 20)  # the horizon ends the episode: terminated, never truncated
        self.assertTrue(terminated)
        self.assertFalse(truncated)
        with self.assertRaises(ValueError):
            env.step(listen)  # after the end, before reset

    def test_a_seed_replays_and_none_continues(self):
        env = metarl.make("bandit")
        def episode(seed):
            env.reset(seed=seed)
            return [env.step(t % 2)[1] for t in range(10)]
        self.assertEqual(episode(7), episode(7))
        first = episode(7)
        env.reset()  # continues the stream: another task sample
        self.assertEqual(len([env.step(0)[1] for _ in range(10)]), 10)
        self.assertEqual(episode(7), first)

    def test_bad_input_is_a_value_error(self):
        with self.assertRaisesRegex(ValueError, "unknown task"):
            metarl.make("no_such_task")
        env = metarl.make("tiger_s08")
        env.reset(seed=1)
        with self.assertRaisesRegex(ValueError, "not in"):
            env.step(3)
        cart = metarl.make("cart")
        cart.reset(seed=1)
        with self.assertRaisesRegex(ValueError, "box action"):
            cart.step(np.zeros(5, np.float32))

    def test_actions_outside_the_space_are_refused_not_truncated(self):
        env = metarl.make("tiger_s08")
        for bad in (np.float64(2.9), 2.9, float("nan"), "2", True):
            env.reset(seed=1)
            with self.assertRaisesRegex(TypeError, r"a discrete action is an integer in \[0, 3\)"):
                env.step(bad)
        env.reset(seed=1)
        for good in (2, np.int64(2), np.array(2)):
            env.reset(seed=1)
            self.assertEqual(env.step(good)[1], -1.0)  # a listen
        vec = metarl.make_vec("tiger_s08", num_envs=3, seed=1)
        vec.reset()
        for bad in (np.array([2.9, 1, 1]), ["a", "b", "c"], [0.0, 1.0, 1.0]):
            with self.assertRaisesRegex(TypeError, "one integer action per env"):
                vec.step(bad)
        self.assertEqual(list(vec.step(np.array([2, 2, 2]))[1]), [-1.0, -1.0, -1.0])
        cart = metarl.make("cart")
        for bad in (np.array([np.nan], np.float32), np.array([np.inf])):
            cart.reset(seed=1)
            with self.assertRaisesRegex(metarl.Error, "non-finite value"):
                cart.step(bad)
        with self.assertRaisesRegex(TypeError, "got a string"):
            cart.step("0.5")
        carts = metarl.make_vec("cart", num_envs=2, seed=1)
        carts.reset()
        with self.assertRaisesRegex(metarl.Error, "env 1's action has a non-finite value"):
            carts.step(np.array([[0.1], [np.nan]], np.float32))
        obs = carts.step(np.array([[0.1], [0.2]], np.float32))[0]  # nothing stepped by the refused call
        self.assertTrue(np.isfinite(obs).all())

    def test_sizes_past_the_memory_are_refused_before_allocating(self):
        # The kernel would kill the process part-way; the estimate refuses first, naming itself.
        with self.assertRaisesRegex(metarl.Error, r"2000000000 environments of .* needs about .* of memory"):
            metarl.make_vec("tiger_s08", num_envs=2_000_000_000)
        with self.assertRaisesRegex(metarl.Error, r"10000000000 episode returns"):
            metarl.bayes("tiger_s08", episodes=10_000_000_000)

    def test_a_perfectly_informative_listen_is_solved(self):
        # tiger(accuracy=1) is at the schema's bound: it once divided by a zero likelihood.
        result = metarl.bayes("tiger(accuracy=1)", episodes=200)
        self.assertAlmostEqual(result["solvers"][0]["value"], 8.5, places=6)

    def test_task_strings_and_box_actions(self):
        env = metarl.make("tiger(accuracy=0.7,horizon=5)")
        self.assertEqual(env.spec["horizon"], 5)
        cart = metarl.make("cart")
        obs, _ = cart.reset(seed=2)
        obs, reward, terminated, truncated, _ = cart.step(np.zeros(cart.spec["action"]["dim"], np.float32))
        self.assertTrue(math.isfinite(reward))
        self.assertIn("tiger_s08", metarl.tasks())

    def test_tasks_without_observations(self):
        # The bandits see no observation (obs_dim 0): empty arrays, rewards in the inputs.
        vec = metarl.make_vec("bandit", num_envs=3, seed=2)
        obs, info = vec.reset()
        self.assertEqual(obs.shape, (3, 0))
        obs, rewards, *_ , info = vec.step(np.array([0, 1, 0]))
        self.assertEqual(obs.shape, (3, 0))
        np.testing.assert_array_equal(info["inputs"][:, -1], rewards)  # x_t ends with r_{t-1}
        env = metarl.make("bandit")
        obs, _ = env.reset(seed=1)
        self.assertEqual(obs.shape, (0,))
        obs, reward, *_ = env.step(1)
        agent = metarl.BayesAgent("bandit")
        agent.reset(obs)
        agent.update(1, obs, reward)
        self.assertIn(agent.act(), (0, 1))

    def test_vec_env_steps_every_env_into_arrays(self):
        vec = metarl.make_vec("tiger_s08", num_envs=5, seed=4)
        obs, info = vec.reset()
        self.assertEqual(obs.shape, (5, 2))
        self.assertEqual(info["inputs"].shape, (5, 6))
        listen = vec.spec["action_names"].index("listen")
        total = np.zeros(5)
        while info["active"].any():
            obs, rewards, terminated, truncated, info = vec.step(np.full(5, listen))
            total += rewards * info["active"]
            # x_t = (o_t, one-hot a_{t-1}, r_{t-1}): the inputs hold what was just done.
            np.testing.assert_array_equal(info["inputs"][:, :2], obs)
            self.assertTrue((info["inputs"][:, 2 + listen] == 1).all())
        self.assertTrue(terminated.all())
        self.assertEqual(info["t"], 20)
        again = metarl.make_vec("tiger_s08", num_envs=5, seed=4)
        np.testing.assert_array_equal(again.reset()[0], vec.reset(seed=4)[0])


class Bayes(unittest.TestCase):
    def test_bayes_equals_the_cli(self):
        printed = subprocess.run([CLI, "bayes", "--task", "tiger_s08", "--episodes", "3000", "--seed", "5", "--json"],
                                 check=True, capture_output=True, text=True).stdout
        self.assertEqual(without_timings(metarl.bayes("tiger_s08", episodes=3000, seed=5)),
                         without_timings(json.loads(printed)))

    def test_the_agent_earns_its_value_in_python_episodes(self):
        # The Bayes agent stepping a Python env through its own filter gets, over many
        # episodes, the return the report's Monte Carlo estimates (within 4 standard errors).
        task = "tiger_d08"
        agent = metarl.BayesAgent(task)
        report = metarl.bayes(task, episodes=4000, seed=1)["solvers"][0]
        self.assertEqual(report["name"], agent.solver)
        self.assertEqual(report["value"], agent.value)
        env = metarl.make(task)
        returns = []
        for episode in range(1500):
            obs, _ = env.reset(seed=100 + episode)
            agent.reset(obs)
            total, done = 0.0, False
            while not done:
                action = agent.act()
                obs, reward, terminated, truncated, _ = env.step(action)
                agent.update(action, obs, reward)
                total += reward
                done = terminated or truncated
            returns.append(total)
        sem = math.hypot(np.std(returns) / math.sqrt(len(returns)), report["mc_return_sem"])
        self.assertLess(abs(np.mean(returns) - report["mc_return_mean"]), 4 * sem)

    def test_the_filter_is_the_posterior(self):
        # Tiger, accuracy 0.8: after hearing the tiger at the left door twice (o = (1, 0)),
        # P(tiger left) = 0.8^2 / (0.8^2 + 0.2^2).
        f = metarl.make_filter("tiger_s08")
        f.reset()
        np.testing.assert_allclose(f.belief, [0.5])
        listen = metarl.spec("tiger_s08")["action_names"].index("listen")
        left = np.array([1, 0], np.float32)
        f.update(listen, left, -1.0)
        f.update(listen, left, -1.0)
        self.assertAlmostEqual(float(f.belief[0]), 0.64 / 0.68, places=12)
        agent = metarl.BayesAgent("tiger_s08")
        self.assertEqual(agent.act_on(np.array([0.5]), 20), listen)

    def test_box_actions_from_the_cart_agent(self):
        agent = metarl.BayesAgent("cart")
        env = metarl.make("cart")
        obs, _ = env.reset(seed=1)
        agent.reset(obs)
        action = agent.act()
        self.assertEqual(action.shape, (env.spec["action"]["dim"],))
        obs, reward, *_ = env.step(action)
        agent.update(action, obs, reward)


class Policies(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.runs = {}
        for name, config, task in [("rl2", "tiger_s08/rl2.json", None), ("predictive", "tiger_s08/predictive.json", None),
                                   ("cart", "cart/rl2.json", None)]:
            out = os.path.join(cls.tmp.name, name)
            subprocess.run([CLI, "train", "--config", os.path.join(SRC, "configs", config), "--out", out,
                            "--set", "train.updates=12", "--set", "train.log_interval=6",
                            "--set", "train.checkpoint_interval=6"],
                           check=True, capture_output=True, text=True)
            cls.runs[name] = out

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def trace(self, run, checkpoint, inputs):
        path = os.path.join(self.tmp.name, "inputs.json")
        with open(path, "w") as f:
            json.dump(inputs.tolist(), f)
        out = subprocess.run([TRACE, run, checkpoint, path], check=True, capture_output=True, text=True).stdout
        return np.array(json.loads(out), np.float32)

    def rollout_inputs(self, policy, task, num_envs, seed):
        """The inputs and outputs of the policy acting on a VecEnv until every episode has ended."""
        vec = metarl.make_vec(task, num_envs=num_envs, seed=seed)
        _, info = vec.reset()
        policy.reset(num_envs)
        inputs, outputs = [], []
        while info["active"].any():  # rows of ended episodes go on through the step, unused
            inputs.append(info["inputs"])
            outputs.append(policy.step(info["inputs"]))
            _, _, _, _, info = vec.step(policy.sample())
        return np.array(inputs), np.array(outputs)

    def test_the_same_inputs_give_the_same_outputs_as_cpp(self):
        for name, task in [("rl2", "tiger_s08"), ("predictive", "tiger_s08"), ("cart", "cart")]:
            for checkpoint in ["untrained", "update_6", "final"]:
                policy = metarl.load_policy(self.runs[name], checkpoint=checkpoint, seed=2)
                self.assertEqual(policy.input_dim, metarl.spec(task)["input_dim"])
                inputs, outputs = self.rollout_inputs(policy, task, num_envs=3, seed=9)
                np.testing.assert_allclose(outputs, self.trace(self.runs[name], checkpoint, inputs), rtol=1e-5,
                                           atol=1e-5, err_msg=f"{name} {checkpoint}")

    def test_state_batches_and_sampling(self):
        policy = metarl.load_policy(self.runs["rl2"], seed=3)
        self.assertEqual(policy.kind, "rl2")
        self.assertEqual(policy.update, 12)
        x = np.zeros(policy.input_dim, np.float32)
        first = policy.step(x)  # one input row: a batch of one
        self.assertEqual(first.shape, (policy.output_dim,))
        state = policy.state.copy()
        policy.reset()
        np.testing.assert_array_equal(policy.step(x), first)
        np.testing.assert_array_equal(policy.state, state)
        policy.reset(4)
        actions = policy.act(np.zeros((4, policy.input_dim), np.float32), greedy=True)
        self.assertEqual(actions.shape, (4,))
        self.assertTrue(((actions >= 0) & (actions < policy.output_dim)).all())
        with self.assertRaisesRegex(ValueError, "batch"):
            policy.step(np.zeros((2, policy.input_dim), np.float32))
        cart = metarl.load_policy(self.runs["cart"])
        self.assertTrue(cart.continuous)
        self.assertEqual(cart.act(np.zeros(cart.input_dim, np.float32)).shape, (1, cart.output_dim))

    def test_missing_runs_and_checkpoints_are_value_errors(self):
        with self.assertRaisesRegex(ValueError, "not a metarl run"):
            metarl.load_policy(self.tmp.name)
        with self.assertRaisesRegex(ValueError, "it has: final, untrained, update_6"):
            metarl.load_policy(self.runs["rl2"], checkpoint="update_7")


if __name__ == "__main__":
    unittest.main(verbosity=2)
