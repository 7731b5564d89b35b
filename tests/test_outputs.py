"""Outputs: a folder is replaced only when r2s2r wrote it, a killed run leaves the old folder and
its temporary is removed by the next run, and --overwrite is the one way to replace a user's folder."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

R2S2R = [sys.executable, "-m", "r2s2r.cli"]


def _tree(d):
    return {p.relative_to(d): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


def test_a_killed_run_leaves_the_old_output_and_the_next_run_cleans_up(tmp_path):
    out = tmp_path / "scenes"
    subprocess.run([*R2S2R, "scenes", "generate", "--count", "1", "--out", out], check=True, capture_output=True)
    before = _tree(out)
    # Killed while it samples (2,000 scenes take minutes); its temporary sibling, had it got that
    # far, would stay behind.
    p = subprocess.Popen(
        [*R2S2R, "scenes", "generate", "--count", "2000", "--seed", "3", "--out", out],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    time.sleep(3.0)
    assert p.poll() is None, "the run ended before it could be killed"
    p.send_signal(signal.SIGKILL)
    p.wait()
    assert _tree(out) == before, "a killed run changed the old output"
    stale = tmp_path / f".scenes.tmp-{p.pid}"
    stale.mkdir(exist_ok=True)  # as if the kill came during the write
    subprocess.run([*R2S2R, "scenes", "generate", "--count", "1", "--seed", "4", "--out", out], check=True)
    assert _tree(out) != before
    assert sorted(os.listdir(tmp_path)) == ["scenes"], "a stale temporary was left"


def test_overwrite_replaces_a_users_folder_and_only_with_the_flag(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    p = subprocess.run([*R2S2R, "scenes", "generate", "--count", "1", "--out", out], capture_output=True, text=True)
    assert p.returncode == 2 and "--overwrite" in p.stderr, p.stderr
    assert (out / "notes.txt").read_text() == "mine"
    cmd = [*R2S2R, "scenes", "generate", "--count", "1", "--out", out, "--overwrite"]
    subprocess.run(cmd, check=True, capture_output=True)
    assert not (out / "notes.txt").exists() and (out / "test_0000.json").is_file()
    assert (out / ".r2s2r-output").is_file()


@pytest.mark.parametrize("verb", ["rearrange"])
def test_rearranging_into_an_earlier_rearrangement_replaces_it(tmp_path, verb):
    src, out = tmp_path / "src", tmp_path / "r"
    subprocess.run([*R2S2R, "scenes", "generate", "--count", "1", "--out", src], check=True, capture_output=True)
    for seed in ("1", "2"):
        subprocess.run([*R2S2R, "scenes", verb, src, "--seed", seed, "--out", out], check=True, capture_output=True)
    p = subprocess.run([*R2S2R, "scenes", "generate", "--count", "1", "--out", out], capture_output=True, text=True)
    assert p.returncode == 2 and "scenes rearrange" in p.stderr, p.stderr
