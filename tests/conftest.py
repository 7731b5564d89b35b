"""Shared fixtures: tiny scenes generated from a seed, never downloaded."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

R2S2R = [sys.executable, "-m", "r2s2r.cli"]
# The torch side (agents/) lives in the checkout, beside the installed r2s2r package.
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def r2s2r(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    """Run the command-line tool; return the finished process (text output)."""
    return subprocess.run([*R2S2R, *args], capture_output=True, text=True, check=check)


@pytest.fixture(scope="session")
def scene_dir(tmp_path_factory) -> str:
    """Two test scenes, seed 3."""
    out = tmp_path_factory.mktemp("scenes") / "test"
    r2s2r("scenes", "generate", "--split", "test", "--count", "2", "--seed", "3", "--out", os.fspath(out))
    return os.fspath(out)


SHIPPED_SCENE = os.path.join(os.path.dirname(__file__), "..", "scenes", "default", "test_0000.json")


@pytest.fixture(scope="session")
def small_labels(tmp_path_factory) -> str:
    """Labels of the shipped scene test_0000 (ground truth, Panda): 200 candidates x 3 trials, seed 0."""
    from r2s2r.label import label

    out = tmp_path_factory.mktemp("labels") / "test_0000.npz"
    label(SHIPPED_SCENE, out, candidates=200, trials=3, seed=0, progress=False)
    return os.fspath(out)
