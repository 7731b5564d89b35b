"""Every stage's bytes on the shipped scene test_0000, pinned: the package-boundary refactor (stage
runners in the core, typed values across the FFI) kept them, and later refactors must too.

The hashes were taken before that change and again after it, with the same seeds. A change that
means to alter a stage's output updates its hash here and says so. ConvONet replicas are left out:
torch's float32 kernels may round differently on another CPU."""

from __future__ import annotations

import hashlib
import os

import numpy as np
import pytest
import r2s2r as _registers_the_envs  # noqa: F401
from conftest import SHIPPED_SCENE, r2s2r

PINNED = {
    # Hardening: the folder now holds its .r2s2r-output marker (without it: e6030baca826380a), and
    # an observation records its scene's id.
    "scenes": "cb56af1945798a69",
    "observe": "aa046c2c471040fb",
    "label": "0c0af180bcd56b93",
    "reconstruct_gt": "3feb9780ac28021e",
    "reconstruct_hull": "bbc2208e283f1887",
    "env": "c943be925fc72288",
}


def digest(path) -> str:
    h = hashlib.sha256()
    if os.path.isdir(path):
        for root, _, files in sorted(os.walk(path)):
            for f in sorted(files):
                p = os.path.join(root, f)
                h.update(os.path.relpath(p, path).encode())
                h.update(open(p, "rb").read())
    else:
        h.update(open(path, "rb").read())
    return h.hexdigest()[:16]


@pytest.fixture(scope="module")
def stage_bytes(tmp_path_factory) -> dict[str, str]:
    t = tmp_path_factory.mktemp("stages")
    out = {}
    r2s2r("scenes", "generate", "--split", "test", "--count", "2", "--seed", "5", "--out", str(t / "scenes"))
    out["scenes"] = digest(t / "scenes")
    obs = t / "obs.npz"
    r2s2r("observe", SHIPPED_SCENE, "--cameras", "6", "--noise", "kinect", "--seed", "0", "--out", str(obs))
    out["observe"] = digest(obs)
    r2s2r("label", SHIPPED_SCENE, "--candidates", "60", "--trials", "2", "--seed", "0", "--out", str(t / "l.npz"))
    out["label"] = digest(t / "l.npz")
    for m in ("gt", "hull"):
        rep = t / f"rep_{m}"
        r2s2r("reconstruct", str(obs), "--scene", SHIPPED_SCENE, "--method", m, "--out", str(rep / "replica.json"))
        out[f"reconstruct_{m}"] = digest(rep)
    import gymnasium as gym

    env = gym.make("R2S2RGrasp")
    o, _ = env.reset(seed=3)
    h = hashlib.sha256()
    for k in sorted(o):
        h.update(np.ascontiguousarray(o[k]).tobytes())
    _, r, term, trunc, info = env.step(np.array([0.1, -0.2, 0.1, 0, 0, 0, 0, 0.5], dtype=np.float32))
    h.update(repr((r, term, trunc, info.get("failure_reason"), info.get("is_success"))).encode())
    out["env"] = h.hexdigest()[:16]
    return out


@pytest.mark.parametrize("stage", sorted(PINNED))
def test_regress_stage_bytes_are_unchanged(stage_bytes, stage):
    assert stage_bytes[stage] == PINNED[stage]
