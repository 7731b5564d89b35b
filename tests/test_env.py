"""The Gymnasium envs R2S2RGrasp and R2S2RClutterRemoval: registration, the env checker,
seeding, scripted grasps on a lone can, bad actions, rendering and the vector envs."""

from __future__ import annotations

import json
import shutil
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import r2s2r  # noqa: F401  (registers the ids)
from gymnasium.utils.env_checker import check_env

DEFAULT = Path(__file__).resolve().parents[1] / "scenes" / "default"


def same(a, b) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    return np.asarray(a).tobytes() == np.asarray(b).tobytes() and np.asarray(a).dtype == np.asarray(b).dtype


@pytest.fixture(scope="module")
def can_scenes(tmp_path_factory) -> Path:
    """A scene with one can from the shipped set (6.0 cm across, 11.8 cm tall), standing upright
    at the table centre."""
    out = tmp_path_factory.mktemp("can")
    scene = json.loads((DEFAULT / "test_0003.json").read_text())
    can = next(o for o in scene["objects"] if o["object"] == "can_0119")
    can["pose"] = {"position": [0.0, 0.0, 0.0], "quaternion": [0.0, 0.0, 0.0, 1.0]}
    (out / "meshes").mkdir()
    for key in ("mesh", "parts"):
        shutil.copy(DEFAULT / can[key], out / can[key])
    scene.update(id="test_can", objects=[can])
    (out / "test_can.json").write_text(json.dumps(scene))
    return out


def top_down(x: float, y: float, z: float) -> np.ndarray:
    """Approach along world -z, closing along world x."""
    m = np.eye(4)
    m[:3, :3] = np.diag([1.0, -1.0, -1.0])
    m[:3, 3] = [x, y, z]
    return m


def can_size(scenes: Path) -> tuple[float, float]:
    """Height and diameter of the lone can, measured in the env's own point cloud."""
    # A workspace just above the table centre keeps the cloud on the can, not the table top.
    env = gym.make(
        "R2S2RGrasp",
        scenes=scenes,
        split="all",
        obs_mode="pointcloud",
        num_cameras=6,
        workspace=[-0.1, -0.1, 0.002, 0.1, 0.1, 0.3],
    )
    obs, _ = env.reset(seed=0)
    pts = obs["points"][obs["segmentation"] == 1]
    assert len(pts) > 100, "the can is not visible"
    return float(pts[:, 2].max()), float(2 * np.abs(pts[:, :2]).max())


def test_make_warns_nothing_and_check_env_passes():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make("R2S2RGrasp")
        clutter = gym.make("R2S2RClutterRemoval")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
        check_env(clutter.unwrapped)
    assert not caught, [str(w.message) for w in caught]
    assert env.unwrapped.metadata["protocol_version"] == 1


@pytest.mark.parametrize("obs_mode", ["depth", "pointcloud", "tsdf"])
def test_every_obs_mode_lies_in_its_space_and_carries_ids(obs_mode):
    env = gym.make("R2S2RGrasp", obs_mode=obs_mode, target="random")
    obs, info = env.reset(seed=5)
    assert env.observation_space.contains(obs), {k: (v.dtype, v.shape) for k, v in obs.items()}
    seg = obs["segmentation"]
    objects = set(np.unique(seg)) - {0, 65535}
    assert objects and max(objects) <= info["objects_left"], objects
    assert obs["target"][0] == info["target_id"] > 0
    if obs_mode == "tsdf":
        assert 0.4 < obs["tsdf"].max() <= 1.0 and (obs["tsdf"] == 0).any()


def test_same_seed_gives_the_same_bytes_and_outcome():
    runs = []
    for _ in range(2):
        env = gym.make("R2S2RGrasp", variant="rearranged", noise="kinect")
        env.action_space.seed(3)
        obs, info = env.reset(seed=11)
        runs.append((obs, info, env.step(env.action_space.sample())))
    (o1, i1, s1), (o2, i2, s2) = runs
    assert same(o1, o2) and i1 == i2
    assert same(s1[0], s2[0]) and s1[1:] == s2[1:]
    assert i1["scene_id"].endswith("_rearranged") and i1["variant"] == "rearranged"
    other, info = env.reset(seed=12)
    assert info["episode_seed"] != i1["episode_seed"] and not same(other, o1)


def test_top_down_grasp_on_a_lone_can_succeeds_and_into_the_table_fails(can_scenes):
    height, diameter = can_size(can_scenes)
    env = gym.make("R2S2RGrasp", scenes=can_scenes, split="all")
    env.reset(seed=1)
    assert diameter + 0.005 < env.unwrapped._spec["max_width"], diameter
    action = env.unwrapped.grasp_to_action(top_down(0.0, 0.0, height - 0.03), diameter + 0.005)
    _, reward, terminated, truncated, info = env.step(action)
    assert info["is_success"] and reward == 1.0 and terminated and not truncated, info
    assert info["grasped_object_id"] == 1 and info["failure_reason"] is None and not info["neighbours_disturbed"]
    env.reset(seed=1)
    _, reward, _, _, info = env.step(env.unwrapped.grasp_to_action(top_down(0.0, 0.0, -0.02), diameter))
    assert not info["is_success"] and reward == 0.0 and info["failure_reason"] == "collision_on_approach", info
    assert info["grasped_object_id"] == 0


def test_clutter_removal_clears_the_lone_can_and_stops_after_two_failures(can_scenes):
    height, diameter = can_size(can_scenes)
    env = gym.make("R2S2RClutterRemoval", scenes=can_scenes, split="all")
    env.reset(seed=2)
    _, _, terminated, truncated, info = env.step(
        env.unwrapped.grasp_to_action(top_down(0.0, 0.0, height - 0.03), diameter + 0.005)
    )
    assert info["is_success"] and terminated and not truncated and info["objects_left"] == 0, info
    env.reset(seed=2)
    miss = env.unwrapped.grasp_to_action(top_down(0.3, 0.3, 0.05), 0.05)
    _, _, terminated, truncated, info = env.step(miss)
    assert not (terminated or truncated) and info["failure_reason"] == "empty" and info["objects_left"] == 1
    _, _, terminated, truncated, info = env.step(miss)
    assert truncated and not terminated and info["attempts"] == 2


def test_bad_actions_follow_the_documented_rules():
    env = gym.make("R2S2RGrasp")
    env.reset(seed=0)
    nan = np.zeros(8, dtype=np.float32)
    nan[3] = np.nan
    with pytest.raises(ValueError, match=r"action\[3\]: value NaN"):
        env.step(nan)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(7))
    # Out of bounds is clipped and a zero quaternion means top-down: a valid grasp.
    _, _, terminated, _, info = env.step(np.array([9, -9, 9, 0, 0, 0, 0, 3], dtype=np.float32))
    assert terminated and isinstance(info["is_success"], bool)


def test_render_modes():
    env = gym.make("R2S2RGrasp", render_mode="rgb_array", render_size=(64, 48))
    env.reset(seed=0)
    img = env.render()
    assert img.dtype == np.uint8 and img.shape == (48, 128, 3) and img.std() > 0
    env = gym.make("R2S2RGrasp", render_mode="depth_array")
    obs, _ = env.reset(seed=0)
    depth = env.render()
    assert depth.ndim == 2 and np.array_equal(depth, obs["depth"][0])


def test_async_vector_env_with_two_workers_runs():
    envs = gym.vector.AsyncVectorEnv([lambda: gym.make("R2S2RGrasp") for _ in range(2)])
    try:
        obs, _ = envs.reset(seed=0)
        assert obs["depth"].shape[0] == 2
        envs.action_space.seed(0)
        _, reward, terminated, _, info = envs.step(envs.action_space.sample())
        assert terminated.all() and reward.shape == (2,) and "is_success" in info
    finally:
        envs.close()


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_make_vec_modes(mode):
    envs = gym.make_vec("R2S2RGrasp", num_envs=2, vectorization_mode=mode)
    try:
        envs.reset(seed=0)
        _, _, terminated, _, info = envs.step(envs.action_space.sample())
        assert terminated.all() and "is_success" in info
    finally:
        envs.close()


def test_native_vector_env_matches_single_envs_seeded_seed_plus_i():
    envs = gym.make_vec("R2S2RGrasp", num_envs=2)
    assert type(envs.unwrapped).__name__ == "R2S2RGraspVectorEnv"
    obs, info = envs.reset(seed=20)
    actions = np.zeros((2, 8), dtype=np.float32)
    _, reward, terminated, _, step_info = envs.step(actions)
    for i in range(2):
        single = gym.make("R2S2RGrasp")
        o, inf = single.reset(seed=20 + i)
        assert same({k: v[i] for k, v in obs.items()}, o) and inf["episode_seed"] == info["episode_seed"][i]
        _, r, _, _, si = single.step(actions[i])
        assert step_info["final_info"][i]["failure_reason"] == si["failure_reason"] and reward[i] == r
    assert terminated.all() and obs["depth"].shape[0] == 2


def test_native_vector_env_without_autoreset_leaves_resets_to_the_caller():
    envs = gym.make_vec("R2S2RGrasp", num_envs=2, autoreset_mode="disabled")
    assert envs.metadata["autoreset_mode"] == gym.vector.AutoresetMode.DISABLED
    envs.reset(seed=0)
    _, _, terminated, _, info = envs.step(np.zeros((2, 8), dtype=np.float32))
    assert terminated.all() and "final_info" not in info and "is_success" in info
    with pytest.raises(r2s2r.R2S2RError, match="after the episode ended"):
        envs.step(np.zeros((2, 8), dtype=np.float32))
    obs, info = envs.reset(options={"reset_mask": np.array([True, False])})
    assert obs["depth"].shape[0] == 2 and info["_scene_id"].tolist() == [True, False]
    with pytest.raises(r2s2r.R2S2RError, match="after the episode ended"):
        envs.step(np.zeros((2, 8), dtype=np.float32))  # sub-env 1 still waits for its reset
    envs.reset(options={"reset_mask": np.array([False, True])})
    assert envs.step(np.zeros((2, 8), dtype=np.float32))[2].all()


def test_a_replica_runs_the_physics_while_the_cameras_see_the_scene(can_scenes, tmp_path):
    height, diameter = can_size(can_scenes)
    scene = json.loads((can_scenes / "test_can.json").read_text())
    # A replica whose can stands 20 cm off: the same grasp now closes on air.
    scene.update(id="test_can_replica", source={"kind": "replica", "scene": "test_can", "method": "ground_truth"})
    scene["objects"][0]["pose"]["position"] = [0.2, 0.0, 0.0]
    shutil.copytree(can_scenes / "meshes", tmp_path / "meshes")
    (tmp_path / "test_can_replica.json").write_text(json.dumps(scene))
    grasp = top_down(0.0, 0.0, height - 0.03)
    env = gym.make("R2S2RGrasp", scenes=can_scenes, split="all", replica=tmp_path, obs_mode="pointcloud")
    obs, _ = env.reset(seed=3)
    seen = obs["points"][obs["segmentation"] == 1]
    assert np.abs(seen[:, :2].mean(axis=0)).max() < 0.02, "the cameras must see the scene's can"
    _, _, _, _, info = env.step(env.unwrapped.grasp_to_action(grasp, diameter + 0.005))
    assert info["failure_reason"] == "empty", info
    with pytest.raises(ValueError, match="original variant"):
        gym.make("R2S2RGrasp", scenes=can_scenes, split="all", replica=tmp_path, variant="rearranged")
    with pytest.raises(r2s2r.R2S2RError, match="no replica of scene test_can"):
        gym.make("R2S2RGrasp", scenes=can_scenes, split="all", replica=can_scenes)


def test_clutter_removal_takes_the_grasped_object_away_and_keeps_the_other_ids():
    scene = json.loads((DEFAULT / "test_0003.json").read_text())
    i = next(k for k, o in enumerate(scene["objects"]) if o["object"] == "can_0119")
    x, y, _ = scene["objects"][i]["pose"]["position"]
    pose = np.eye(4)
    # Top-down, closing along world x: a neighbour stands beside the can in y.
    pose[:3, :3] = [[1, 0, 0], [0, -1, 0], [0, 0, -1]]
    pose[:3, 3] = [x, y, 0.088]  # 3 cm below the 11.8 cm can's top
    env = gym.make("R2S2RClutterRemoval")
    obs, info = env.reset(seed=0, options={"scene_id": "test_0003"})
    n = info["objects_left"]
    assert set(np.unique(obs["segmentation"])) - {0, 65535} == set(range(1, n + 1))
    obs, reward, terminated, truncated, info = env.step(env.unwrapped.grasp_to_action(pose, 0.063))
    assert info["is_success"] and info["grasped_object_id"] == i + 1 and reward == 1.0, info
    assert not (terminated or truncated) and info["objects_left"] == n - 1
    assert set(np.unique(obs["segmentation"])) - {0, 65535} == set(range(1, n + 1)) - {i + 1}
