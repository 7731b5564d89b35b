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
