"""Shared fixtures: tiny scenes generated from a seed, never downloaded."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

R2S2R = [sys.executable, "-m", "r2s2r.cli"]


def r2s2r(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    """Run the command-line tool; return the finished process (text output)."""
    return subprocess.run([*R2S2R, *args], capture_output=True, text=True, check=check)


@pytest.fixture(scope="session")
def scene_dir(tmp_path_factory) -> str:
    """Two test scenes, seed 3."""
    out = tmp_path_factory.mktemp("scenes") / "test"
    r2s2r("scenes", "generate", "--split", "test", "--count", "2", "--seed", "3", "--out", os.fspath(out))
    return os.fspath(out)
