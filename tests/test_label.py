"""r2s2r label: the CLI and Python API write a complete, loadable, deterministic label file."""

from __future__ import annotations

import os

import numpy as np
import pytest
from conftest import r2s2r
from r2s2r.label import label, load_labels

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENE = os.path.join(ROOT, "scenes", "default", "test_0003.json")
SMALL = {"candidates": 16, "trials": 2, "cameras": 2, "chunk": 8}


def test_cli_writes_a_label_file_with_every_array(tmp_path):
    out = tmp_path / "labels.npz"
    p = r2s2r(
        "label",
        SCENE,
        "--gripper",
        "panda",
        "--candidates",
        "16",
        "--trials",
        "2",
        "--cameras",
        "2",
        "--seed",
        "3",
        "--quiet",
        "--out",
        os.fspath(out),
    )
    assert "ms per labelled grasp" in p.stdout
    d = load_labels(out)
    n, k = len(d["labels"]), 2
    assert 0 < n <= 16
    assert d["poses"].shape == (n, 4, 4) and d["contacts"].shape == (n, 2, 3)
    assert d["trial_success"].shape == (n, k) and d["trial_reasons"].shape == (n, k)
    assert d["tsdf"].shape == (40, 40, 40) and d["object_tsdfs"].shape[1:] == (40, 40, 40)
    assert d["cloud_points"].shape[1] == 3 and len(d["cloud_ids"]) == len(d["cloud_points"])
    assert d["scene_id"] == "test_0003" and d["method"] == "ground_truth" and d["gripper"] == "panda"
    assert d["config"]["labels"]["trials"] == k
    # Labels follow the mean success and the threshold; the frames are proper rotations.
    np.testing.assert_array_equal(d["labels"], (d["mean_success"] >= 0.7 - 1e-6).astype(np.uint8))
    np.testing.assert_allclose(d["trial_success"].mean(axis=1), d["mean_success"], atol=1e-6)
    r = d["poses"][:, :3, :3]
    np.testing.assert_allclose(np.einsum("nij,nkj->nik", r, r), np.broadcast_to(np.eye(3), r.shape), atol=1e-9)
    np.testing.assert_allclose(r[:, :, 0], d["baseline"], atol=1e-9)
    np.testing.assert_allclose(r[:, :, 2], d["approach"], atol=1e-9)
    assert set(d["reason_names"][c] for c in np.unique(d["trial_reasons"])) <= set(d["reason_names"])


def test_same_seed_same_bytes_from_python(tmp_path):
    a, b = tmp_path / "a.npz", tmp_path / "b.npz"
    label(SCENE, a, seed=5, progress=False, **SMALL)
    label(SCENE, b, seed=5, progress=False, **SMALL)
    assert a.read_bytes() == b.read_bytes()
    assert not (tmp_path / "a.npz.partial").exists()


def test_bad_settings_name_the_field_and_write_nothing(tmp_path):
    out = tmp_path / "labels.npz"
    p = r2s2r("label", SCENE, "--threshold", "1.5", "--out", os.fspath(out), check=False)
    assert p.returncode == 2 and "threshold" in p.stderr and "1.5" in p.stderr
    p = r2s2r("label", SCENE, "--gripper", "no_such_gripper", "--out", os.fspath(out), check=False)
    assert p.returncode == 2 and "no_such_gripper" in p.stderr
    p = r2s2r("label", os.fspath(tmp_path / "missing.json"), "--out", os.fspath(out), check=False)
    assert p.returncode == 2 and "missing.json" in p.stderr
    assert not out.exists()
    with pytest.raises(ValueError, match="sampler"):
        label(SCENE, out, sampler="random")
