#!/usr/bin/env python3
"""Every task through the checks Gymnasium's environment checker (gymnasium.utils.env_checker
.check_env and its passive checker) makes, written here from their documented behaviour, since
Debian ships no gymnasium; and the vector env's next-step autoreset.
Run with PYTHONPATH=build/python."""
import unittest

import numpy as np

import metarl


def assert_obs_in_space(test, obs, space, where):
    test.assertIsInstance(obs, np.ndarray, where)
    test.assertEqual(obs.dtype, space.dtype, f"{where}: obs dtype {obs.dtype}, space {space.dtype}")
    test.assertEqual(obs.shape, space.shape, where)
    test.assertTrue(np.all(np.isfinite(obs)), f"{where}: NaN or inf in the observation")
    test.assertTrue(space.contains(obs), f"{where}: {obs} not in {space}")


def assert_step_result(test, result, env, where):
    test.assertIsInstance(result, tuple)
    test.assertEqual(len(result), 5, f"{where}: step returns (obs, reward, terminated, truncated, info)")
    obs, reward, terminated, truncated, info = result
    assert_obs_in_space(test, obs, env.observation_space, where)
    test.assertIsInstance(reward, (int, float, np.integer, np.floating), f"{where}: reward {reward!r}")
    test.assertTrue(np.isfinite(reward), where)
    test.assertIsInstance(terminated, (bool, np.bool_), where)
    test.assertIsInstance(truncated, (bool, np.bool_), where)
    test.assertIsInstance(info, dict, where)


def rollout(env, seed, steps):
    """(obs, reward, terminated, truncated) of the actions the action space samples (seeded)."""
    env.action_space.seed(seed)
    out = [env.reset(seed=seed)[0].tolist()]
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        out.append((obs.tolist(), float(reward), bool(terminated), bool(truncated)))
        if terminated or truncated:
            out.append(env.reset()[0].tolist())
    return out


class EnvChecker(unittest.TestCase):
    def test_every_task_passes_the_checks(self):
        for task in metarl.tasks():
            with self.subTest(task=task):
                self.check(task)

    def check(self, task):
        env = metarl.make(task)
        # The spaces are spaces: sample() lies in them, seed() makes sample() repeat.
        for space in (env.action_space, env.observation_space):
            for method in ("sample", "contains", "seed"):
                self.assertTrue(callable(getattr(space, method)), method)
            self.assertIsNotNone(space.dtype)
            space.seed(5)
            first = [space.sample() for _ in range(5)]
            space.seed(5)
            again = [space.sample() for _ in range(5)]
            self.assertTrue(all(np.array_equal(a, b) for a, b in zip(first, again)))
            self.assertTrue(all(space.contains(x) for x in first), f"{space} {first}")
        if hasattr(env.action_space, "n"):
            self.assertEqual(env.action_space.n, env.spec["action"]["n"])
            self.assertFalse(env.action_space.contains(env.action_space.n))
            self.assertFalse(env.action_space.contains(1.0))
        else:
            self.assertEqual(env.action_space.shape, (env.spec["action"]["dim"],))
            self.assertFalse(env.action_space.contains(np.full(env.action_space.shape, np.nan, np.float32)))
        # metadata, render_mode, np_random, unwrapped
        self.assertIsInstance(env.metadata, dict)
        self.assertIn("render_modes", env.metadata)
        self.assertIsNone(env.render_mode)
        self.assertIs(env.unwrapped, env)
        # reset: (obs, info), obs in the space, info a dict; the same seed the same obs and
        # np_random; options accepted; a seedless reset continues.
        result = env.reset(seed=123)
        self.assertIsInstance(result, tuple)
        self.assertEqual(len(result), 2)
        obs, info = result
        assert_obs_in_space(self, obs, env.observation_space, f"{task} reset")
        self.assertIsInstance(info, dict)
        self.assertIsInstance(env.np_random, np.random.Generator)
        draw = env.np_random.random()
        obs2, _ = env.reset(seed=123)
        np.testing.assert_array_equal(obs, obs2)
        self.assertEqual(env.np_random.random(), draw)  # reseeded the same way
        obs3, info3 = env.reset()
        assert_obs_in_space(self, obs3, env.observation_space, f"{task} reset without seed")
        env.reset(seed=123, options={})
        env.reset(options=None)
        with self.assertRaises(TypeError):
            env.reset(options=3)
        # step: the passive checker's types, at every step of a few episodes.
        env.reset(seed=7)
        env.action_space.seed(7)
        for step in range(3 * env.spec["horizon"]):
            result = env.step(env.action_space.sample())
            assert_step_result(self, result, env, f"{task} step {step}")
            if result[2] or result[3]:
                env.reset()
        # Determinism: two envs, the same seed and actions, the same trajectory.
        other = metarl.make(task)
        self.assertEqual(rollout(env, 42, 40), rollout(other, 42, 40))
        # close(), twice, and as a context manager.
        env.close()
        env.close()
        with metarl.make(task) as third:
            third.reset(seed=1)


class VectorEnv(unittest.TestCase):
    def test_spaces_are_batched(self):
        vec = metarl.make_vec("tiger_s08", num_envs=3)
        self.assertEqual(vec.single_action_space, metarl.Discrete(3))
        self.assertEqual(vec.action_space, metarl.MultiDiscrete([3, 3, 3]))
        self.assertEqual(vec.observation_space.shape, (3, 2))
        self.assertTrue(vec.action_space.contains(vec.action_space.sample()))
        carts = metarl.make_vec("cart", num_envs=2)
        self.assertEqual(carts.action_space.shape, (2, 1))
        obs, _ = carts.reset(seed=1, options={})
        self.assertTrue(carts.observation_space.contains(obs))
        self.assertIsNone(vec.metadata["autoreset_mode"])

    def test_next_step_autoreset(self):
        # Gymnasium's next-step autoreset: the step after an episode ends resets that env (its
        # action ignored) and returns its first observation, reward 0, neither flag.
        vec = metarl.make_vec("tiger_s08", num_envs=2, seed=3, autoreset=True)
        self.assertEqual(vec.metadata["autoreset_mode"], "next_step")
        vec.reset(seed=3)
        obs, reward, terminated, truncated, _ = vec.step(np.array([0, 2]))  # env 0 opens a door: ends
        self.assertEqual(list(terminated), [True, False])
        self.assertIn(reward[0], (10.0, -100.0))
        obs, reward, terminated, truncated, _ = vec.step(np.array([5, 2]))  # env 0's action ignored
        self.assertEqual(list(obs[0]), [0.0, 0.0])  # tiger's first observation
        self.assertEqual((reward[0], terminated[0], truncated[0]), (0.0, False, False))
        self.assertEqual(reward[1], -1.0)
        obs, reward, terminated, _, _ = vec.step(np.array([2, 2]))  # env 0 listens in its new episode
        self.assertEqual(list(reward), [-1.0, -1.0])
        # Without autoreset (the default) an ended env stays ended until reset().
        plain = metarl.make_vec("tiger_s08", num_envs=2, seed=3)
        plain.reset(seed=3)
        plain.step(np.array([0, 2]))
        self.assertEqual(plain.step(np.array([5, 2]))[1][1], -1.0)  # env 0 not stepped: its action unread

    def test_autoreset_runs_forever_and_counts_episodes(self):
        vec = metarl.make_vec("bandit", num_envs=4, seed=1, autoreset=True)
        vec.reset(seed=1)
        vec.action_space.seed(1)
        ends = 0
        for _ in range(200):  # five horizons of 40
            _, _, terminated, truncated, _ = vec.step(vec.action_space.sample())
            ends += int(np.sum(terminated | truncated))
        self.assertEqual(ends, 4 * 4)  # each env: 4 episodes of 40 steps and a reset step each (41 steps)


if __name__ == "__main__":
    unittest.main()
