"""Pickling and deep-copying the envs, mid-episode and mid-round included: the copy continues
with the same steps and the same episodes as the original. Also the envs' signatures, whose
defaults are the Rust core's."""

from __future__ import annotations

import copy
import inspect
import json
import pickle
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import r2s2r
from r2s2r import _r2s2r
from r2s2r.envs import R2S2RGraspEnv, R2S2RGraspVectorEnv

DEFAULT = Path(__file__).resolve().parents[1] / "scenes" / "default"

#: A top-down grasp at the workspace centre, half open: a valid action in every scene.
ACTION = np.array([0.0, 0.0, -0.6, 0.0, 0.0, 0.0, 0.0, 0.5], dtype=np.float32)


def round_trip(env):
    return pickle.loads(pickle.dumps(env))


COPIES = [pytest.param(round_trip, id="pickle"), pytest.param(copy.deepcopy, id="deepcopy")]


def same(a, b) -> bool:
    """Equal down to the bytes of every array, through dicts, tuples and object arrays."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (tuple, list)):
        return type(a) is type(b) and len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray):
        if not (isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape):
            return False
        if a.dtype == object:
            return all(same(x, y) for x, y in zip(a.ravel(), b.ravel()))
        return a.tobytes() == b.tobytes()
    return type(a) is type(b) and a == b


def assert_same_future(env, twin, actions) -> None:
    """The next step, then a fresh unseeded episode and its first step, agree."""
    assert same(env.step(actions), twin.step(actions))
    assert same(env.reset(), twin.reset())
    assert same(env.step(actions), twin.step(actions))


@pytest.mark.parametrize("make_copy", COPIES)
@pytest.mark.parametrize("env_id", ["R2S2RGrasp", "R2S2RClutterRemoval"])
def test_a_copy_after_reset_takes_the_same_steps_and_episodes(env_id, make_copy):
    env = gym.make(env_id)
    env.reset(seed=7)
    if env_id == "R2S2RClutterRemoval":
        # Mid-round: the attempt so far is replayed too (one failure does not end the round).
        _, _, terminated, truncated, info = env.step(ACTION)
        assert not (terminated or truncated) and info["attempts"] == 1, info
    env.action_space.seed(3)
    twin = make_copy(env)
    assert str(twin) == str(env) and twin.spec == env.spec, "the wrappers and the spec come along"
    assert twin.unwrapped._core is not env.unwrapped._core
    assert same(twin.action_space.sample(), env.action_space.sample()), "the space's generator comes along"
    assert_same_future(env, twin, ACTION)


@pytest.mark.parametrize("make_copy", COPIES)
def test_a_clutter_round_copied_after_a_removal_goes_on_in_the_same_scene(make_copy):
    # The can of test_0003, grasped from above (as test_env's clutter test does): it is taken
    # away and its neighbours settle, which the copy must replay to see the same table.
    scene = json.loads((DEFAULT / "test_0003.json").read_text())
    x, y, _ = next(o for o in scene["objects"] if o["object"] == "can_0119")["pose"]["position"]
    pose = np.eye(4)
    pose[:3, :3] = [[1, 0, 0], [0, -1, 0], [0, 0, -1]]
    pose[:3, 3] = [x, y, 0.088]
    env = gym.make("R2S2RClutterRemoval", target="nearest_centre")
    _, info = env.reset(seed=0, options={"scene_id": "test_0003"})
    n = info["objects_left"]
    obs, _, _, _, info = env.step(env.unwrapped.grasp_to_action(pose, 0.063))
    assert info["is_success"] and info["objects_left"] == n - 1, info
    twin = make_copy(env)
    assert same(twin.unwrapped.render(), env.unwrapped.render())
    assert_same_future(env, twin, ACTION)


def test_an_ended_episode_stays_ended_in_the_copy():
    env = gym.make("R2S2RGrasp", render_mode="depth_array")
    env.reset(seed=1)
    env.step(ACTION)
    twin = round_trip(env)
    assert same(twin.render(), env.render())
    for e in (env, twin):
        with pytest.raises(r2s2r.R2S2RError, match="after the episode ended"):
            e.unwrapped.step(ACTION)
    assert same(env.reset(), twin.reset())


def test_a_fresh_env_copies_without_an_episode():
    env = R2S2RGraspEnv(obs_mode="tsdf")
    twin = copy.deepcopy(env)
    assert twin._core.episodes() == [None]
    assert same(env.reset(seed=4), twin.reset(seed=4))


@pytest.mark.parametrize("make_copy", COPIES)
def test_the_native_vector_env_copies_every_sub_env(make_copy):
    envs = gym.make_vec("R2S2RGrasp", num_envs=2)
    assert type(envs) is R2S2RGraspVectorEnv
    envs.reset(seed=[30, 41])
    twin = make_copy(envs)
    assert twin.spec == envs.spec and twin.metadata == envs.metadata
    # Every step ends both episodes, so it also checks the autoreset's seeds.
    assert_same_future(envs, twin, np.stack([ACTION, -ACTION]))


def test_a_vector_env_without_autoreset_copies_a_partly_reset_batch():
    envs = gym.make_vec("R2S2RClutterRemoval", num_envs=2, autoreset_mode="disabled")
    envs.reset(seed=5)
    envs.step(np.stack([ACTION, ACTION]))
    envs.reset(options={"reset_mask": np.array([False, True]), "variant": "rearranged"})
    twin = round_trip(envs)
    assert same(twin.unwrapped._core.episodes(), envs.unwrapped._core.episodes())
    assert same(envs.step(np.stack([ACTION, ACTION])), twin.step(np.stack([ACTION, ACTION])))


def test_signatures_show_the_cores_defaults_and_the_vector_env_takes_the_same():
    defaults = _r2s2r.env_defaults()
    single = inspect.signature(R2S2RGraspEnv).parameters
    vector = inspect.signature(R2S2RGraspVectorEnv).parameters
    assert all(p.kind is p.KEYWORD_ONLY for p in single.values())
    for name, value in defaults.items():
        assert single[name].default == value and single[name].annotation != inspect.Parameter.empty, name
        assert vector[name].default == value, name
    assert set(single) <= set(vector) and {"num_envs", "autoreset_mode"} <= set(vector)
    assert defaults["num_cameras"] == 3 and defaults["image_size"] == (320, 240)
    with pytest.raises(TypeError, match="num_camera"):
        R2S2RGraspVectorEnv(2, num_camera=4)
    with pytest.raises(ValueError, match="num_envs: value 0"):
        R2S2RGraspVectorEnv(0)
    with pytest.raises(ValueError, match="render_size: value"):
        R2S2RGraspEnv(render_mode="rgb_array", render_size=(8, 8)).render()
