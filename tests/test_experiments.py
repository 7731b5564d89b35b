"""Every grasping experiment runs end to end at its CI size (``--quick``), sharing one stage cache."""

from __future__ import annotations

import csv
import math
import os

import pytest
from conftest import r2s2r

EXPERIMENTS = ["baselines", "labelling", "vgn-negatives", "categories", "generalization", "gripper-transfer"]


@pytest.fixture(scope="module")
def work(tmp_path_factory) -> str:
    """One stage cache for all experiments, as a user running them in turn would have."""
    return os.fspath(tmp_path_factory.mktemp("experiment-work"))


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_experiment_quick_writes_csv_table_and_plot(name, work, tmp_path):
    out = tmp_path / name
    p = r2s2r("experiment", name, "--quick", "--work", work, "--out", str(out))
    assert f"# Experiment `{name}` (quick)" in p.stdout
    with open(out / f"{name}.csv") as f:
        rows = list(csv.DictReader(f))
    assert rows and {"success_mean", "success_std", "episodes", "attempts"} <= set(rows[0])
    for r in rows:
        m = float(r["success_mean"])
        assert math.isnan(m) or 0.0 <= m <= 1.0
        assert int(r["attempts"]) >= 1
    assert (out / f"{name}.png").read_bytes()[:4] == b"\x89PNG"
    with open(out / f"{name}_attempts.csv") as f:
        attempts = list(csv.DictReader(f))
    assert {"scene", "seed", "object_id", "category", "success", "failure_reason"} <= set(attempts[0])


def test_unknown_experiment_is_a_usage_error(tmp_path):
    p = r2s2r("experiment", "nonsense", "--quick", "--out", str(tmp_path), check=False)
    assert p.returncode == 2 and "nonsense" in p.stderr


def test_a_scene_count_below_one_is_one_clear_error(tmp_path):
    p = r2s2r("experiment", "baselines", "--quick", "--count", "0", "--out", str(tmp_path / "x"), check=False)
    assert p.returncode != 0
    assert "argument --count: 0 is out of range" in p.stderr
    assert "Traceback" not in p.stderr


def test_allow_contact_evaluates_by_vgns_protocol_and_says_so(work, tmp_path):
    # The models are the cached ones of the run above; only the evaluation differs.
    out = tmp_path / "categories"
    p = r2s2r("experiment", "categories", "--quick", "--allow-contact", "--work", work, "--out", str(out))
    assert "VGN's evaluation protocol" in p.stdout
    with open(out / "categories_attempts.csv") as f:
        assert list(csv.DictReader(f)), "no attempts were made"
