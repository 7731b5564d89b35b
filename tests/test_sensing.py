"""`r2s2r observe`, `r2s2r scenes show` and `r2s2r.sensing`: bytes, arrays, pictures, errors."""

from __future__ import annotations

import os

import numpy as np
import pytest
import r2s2r as rr
from conftest import r2s2r


@pytest.fixture(scope="module")
def scene_file(scene_dir) -> str:
    return os.path.join(scene_dir, "test_0000.json")


def test_observe_is_seeded_to_the_byte(scene_file, tmp_path):
    for name, seed in [("a", "1"), ("b", "1"), ("c", "2")]:
        r2s2r(
            "observe", scene_file, "--cameras", "2", "--noise", "kinect", "--seed", seed, "--out", str(tmp_path / name)
        )
    a, b, c = ((tmp_path / n).read_bytes() for n in "abc")
    assert a == b and a != c


def test_observation_arrays_are_metric_depth_and_instance_masks(scene_file, tmp_path):
    out = tmp_path / "obs.npz"
    rr.sensing.observe(scene_file, out, cameras=3, noise="none")
    obs = rr.sensing.load(out)
    depth, masks = obs["depth"], obs["masks"]
    assert depth.shape == (3, 480, 640) and depth.dtype == np.float32
    assert masks.shape == (3, 480, 640) and masks.dtype == np.uint16
    assert obs["intrinsics"].shape == (3, 3, 3) and obs["extrinsics"].shape == (3, 4, 4)
    n = len(rr.scenes.describe(scene_file)["objects"])
    ids = set(np.unique(masks)) - {0, 65535}
    assert ids and ids <= set(range(1, n + 1))
    # Noise-free depth of the table plane: back-project table pixels and check z = 0.
    k, m = obs["intrinsics"][0], masks[0]
    v, u = np.nonzero(m == 65535)
    z = depth[0][v, u]
    rays = np.stack([(u - k[0, 2]) / k[0, 0] * z, (v - k[1, 2]) / k[1, 1] * z, z, np.ones_like(z)])
    world = obs["extrinsics"][0] @ rays
    assert np.abs(world[2]).max() < 1e-3
    # Numpy owns no copy of its own: the arrays come straight from Rust.
    assert not depth.flags["OWNDATA"]


def test_noise_level_zero_equals_no_noise(scene_file, tmp_path):
    rr.sensing.observe(scene_file, tmp_path / "n.npz", cameras=1, noise="none")
    rr.sensing.observe(scene_file, tmp_path / "k.npz", cameras=1, noise="kinect", level=0.0)
    assert np.array_equal(rr.sensing.load(tmp_path / "n.npz")["depth"], rr.sensing.load(tmp_path / "k.npz")["depth"])


def test_show_writes_a_png(scene_file, tmp_path):
    out = tmp_path / "scene.png"
    r2s2r("scenes", "show", scene_file, "--out", str(out), "--width", "64", "--height", "48")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bad_arguments_are_value_errors(scene_file, tmp_path):
    with pytest.raises(ValueError, match="noise"):
        rr.sensing.observe(scene_file, tmp_path / "x.npz", noise="laser")
    with pytest.raises(ValueError, match="rig"):
        rr.sensing.observe(scene_file, tmp_path / "x.npz", rig="dome")
    with pytest.raises(FileNotFoundError):
        rr.sensing.load(tmp_path / "missing.npz")
    assert not (tmp_path / "x.npz").exists()


BENCH_INPUT = os.path.join(os.path.dirname(__file__), "..", "..", "shared", "bench", "sensing", "input")


@pytest.fixture(scope="module")
def observation(scene_file, tmp_path_factory) -> dict:
    out = tmp_path_factory.mktemp("obs") / "obs.npz"
    rr.sensing.observe(scene_file, out, cameras=6, noise="none")
    return rr.sensing.load(out)


def test_tsdf_has_vgn_layout_and_its_surface_is_the_scene(observation):
    t = rr.sensing.tsdf(observation)
    for name in ("tsdf", "weight", "vgn_grid"):
        assert t[name].shape == (40, 40, 40) and t[name].dtype == np.float32
        assert not t[name].flags["OWNDATA"], f"{name} was copied"
    assert t["voxel_size"] == pytest.approx(0.0075)
    assert np.allclose(t["origin"], [-0.15, -0.15, -0.05])
    g = t["vgn_grid"]
    assert ((g == 0) | ((g >= 0.01) & (g <= 0.99))).all()
    assert (t["weight"] > 0).sum() > 10_000
    pts, nrm = t["surface_points"], t["surface_normals"]
    assert pts.shape[1] == 3 and len(pts) == len(nrm) > 500
    # The table top (z = 0) is the lowest surface in the cube; nothing is found below it.
    assert pts[:, 2].min() > -0.5 * 0.0075
    # The same grid from the arrays, and from the file path, is the same grid.
    again = rr.sensing.tsdf(observation["depth"], observation["intrinsics"], observation["extrinsics"])
    assert np.array_equal(again["tsdf"], t["tsdf"])


def test_tsdf_takes_any_cube(observation):
    t = rr.sensing.tsdf(observation, centre=(0.0, 0.0, 0.05), size=0.2, resolution=32, truncation_voxels=3)
    assert t["tsdf"].shape == (32, 32, 32)
    assert np.allclose(t["origin"], [-0.1, -0.1, -0.05])
    with pytest.raises(ValueError, match="resolution"):
        rr.sensing.tsdf(observation, resolution=0)
    with pytest.raises(ValueError, match="origin, centre"):
        rr.sensing.tsdf(observation, origin=(0, 0, 0), centre=(0, 0, 0))


def test_fused_and_object_clouds(observation):
    pts, ids = rr.sensing.fused_cloud(observation)
    assert pts.shape == (len(ids), 3) and ids.dtype == np.uint16
    assert len(pts) == int((observation["depth"] > 0).sum())
    table = pts[ids == 65535]
    assert np.abs(table[:, 2]).max() < 1e-3 or (table[:, 2] < 0).any()  # top at z = 0, sides below
    clouds = rr.sensing.object_clouds(observation)
    n = int(observation["masks"].max(initial=0, where=observation["masks"] != 65535))
    assert len(clouds) == n
    for i, c in enumerate(clouds):
        raw = pts[ids == i + 1]
        assert c.shape[1] == 3 and len(c) <= len(raw)
        if len(c):
            assert np.linalg.norm(c.mean(0) - raw.mean(0)) < 0.01
    down = rr.sensing.object_clouds(observation, voxel=0.005)
    assert sum(map(len, down)) < sum(map(len, clouds))
    empty = dict(observation, masks=np.full_like(observation["masks"], 65535))
    assert all(len(c) == 0 for c in rr.sensing.object_clouds(empty, objects=3))


def _open3d_statistical(points, k, ratio):
    """Open3D's rule, brute force: mean distance to the k nearest (self included), kept when
    0 < d < mean + ratio * std (std with N - 1)."""
    d = np.sqrt(((points[:, None, :] - points[None, :, :]) ** 2).sum(-1))
    avg = np.sort(d, axis=1)[:, :k].mean(1)
    valid = avg > 0
    mean = avg[valid].sum() / len(avg)
    std = np.sqrt(((avg[valid] - mean) ** 2).sum() / (len(avg) - 1))
    return np.nonzero(valid & (avg < mean + ratio * std))[0]


def test_statistical_outliers_keep_what_open3d_keeps():
    rng = np.random.default_rng(0)
    for trial in range(3):
        pts = rng.normal(size=(800, 3)) * [0.05, 0.05, 0.01]
        planted = rng.choice(len(pts), 20, replace=False)
        # Planted well above the flat cloud (sigma 1 cm in z), so Open3D's rule must drop them all.
        pts[planted] = rng.uniform([-0.5, -0.5, 0.2], [0.5, 0.5, 0.5], size=(20, 3))
        kept = rr.sensing.remove_statistical_outliers(pts, 20, 2.0)
        assert kept.dtype == np.int64
        assert np.array_equal(kept, _open3d_statistical(pts, 20, 2.0)), f"trial {trial}"
        assert not np.isin(planted, kept).any()
    kept = rr.sensing.remove_radius_outliers(pts, 5, 0.02)
    d = np.sqrt(((pts[:, None] - pts[None]) ** 2).sum(-1))
    assert np.array_equal(kept, np.nonzero((d < 0.02).sum(1) > 5)[0])
    with pytest.raises(ValueError, match="nb_neighbors"):
        rr.sensing.remove_statistical_outliers(pts, 0)
    with pytest.raises(ValueError, match="points"):
        rr.sensing.remove_statistical_outliers(np.zeros((4, 2)))


def test_voxel_down_sample_and_normals():
    rng = np.random.default_rng(1)
    plane = np.c_[rng.uniform(0, 0.1, (2000, 2)), np.zeros(2000)]
    down = rr.sensing.voxel_down_sample(plane, 0.01)
    assert 50 < len(down["points"]) <= 121 and down["normals"].shape == (0, 3)
    n = rr.sensing.estimate_normals(plane, 30, viewpoint=(0.05, 0.05, 1.0))
    assert n.shape == plane.shape and np.allclose(n, [0, 0, 1], atol=1e-9)
    d = rr.sensing.voxel_down_sample(plane, 0.01, normals=n)
    assert np.allclose(d["normals"], [0, 0, 1])
    with pytest.raises(ValueError, match="voxel"):
        rr.sensing.voxel_down_sample(plane, 0.0)


def test_bad_arrays_are_value_errors(observation):
    k, t = observation["intrinsics"], observation["extrinsics"]
    depth = observation["depth"]
    with pytest.raises(ValueError, match="intrinsics"):
        rr.sensing.tsdf(depth, k[:2], t)
    bad = t.copy()
    bad[0, :3, :3] *= 2
    with pytest.raises(rr.R2S2RError, match="camera 0"):
        rr.sensing.tsdf(depth, k, bad)
    nan = np.full_like(depth, np.nan)
    assert (rr.sensing.tsdf(nan, k, t)["weight"] == 0).all()
    assert len(rr.sensing.fused_cloud(nan, k, t)[0]) == 0


@pytest.mark.skipif(not os.path.isdir(BENCH_INPUT), reason="shared bench input not present")
def test_bench_sensing_prints_the_peer_json_lines():
    import json

    out = r2s2r(
        "bench",
        "sensing",
        "--input",
        BENCH_INPUT,
        "--reps",
        "1",
        "--warmup",
        "0",
        "--threads",
        "1",
        "--tasks",
        "pc_outlier,pc_voxel,tsdf_40",
    )
    lines = [json.loads(x) for x in out.stdout.splitlines() if x.startswith("{")]
    by_task = {x["task"]: x for x in lines}
    assert set(by_task) == {"pc_outlier", "pc_voxel", "tsdf_40"}
    for x in lines:
        assert x["tool"] == "r2s2r" and x["threads"] == 1
        assert all(k in x for k in ("median_ms", "min_ms", "max_ms", "cpu_ms", "reps", "version"))
    # Open3D's counts on the same input (shared/bench/sensing/README.md).
    assert by_task["pc_outlier"]["kept"] == 48_995 and by_task["pc_outlier"]["planted_removed"] == 1000
    assert by_task["pc_voxel"]["kept"] == 28_453
    assert abs(by_task["tsdf_40"]["observed_voxels"] - 54_802) < 100
