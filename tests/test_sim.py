"""r2s2r.sim: grasp trials from Python and the can-grasp bench verb."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from r2s2r import scenes, sim

# The console script next to this interpreter (`python -m r2s2r.cli` needs a __main__).
R2S2R = os.path.join(os.path.dirname(sys.executable), "r2s2r")


def top_down(x: float, y: float, z: float) -> np.ndarray:
    """Approach along world -z, closing along world x."""
    m = np.eye(4)
    m[:3, :3] = np.diag([1.0, -1.0, -1.0])
    m[:3, 3] = [x, y, z]
    return m


@pytest.fixture(scope="module")
def scene_file(tmp_path_factory) -> str:
    """One test scene, seed 3."""
    out = tmp_path_factory.mktemp("scenes") / "test"
    scenes.generate("test", 1, 3, out)
    return sorted(os.path.join(out, f) for f in os.listdir(out) if f.endswith(".json"))[0]


def test_grasp_above_an_object_runs_and_names_its_outcome(scene_file):
    info = scenes.describe(scene_file)
    x, y, _ = info["objects"][0]["position"]
    out = sim.simulate_grasp(scene_file, "panda", top_down(x, y, 0.04), 0.07, 0, seed=1, planner={"noise_scale": 0})
    assert isinstance(out["is_success"], bool)
    assert out["is_success"] or out["failure_reason"] in {
        "collision_on_approach",
        "planning_failure",
        "empty",
        "slip",
        "neighbour_disturbed",
    }


def test_empty_space_fails_with_empty_and_repeats(scene_file):
    a = sim.simulate_grasp(scene_file, "robotiq_2f85", top_down(0.35, 0.35, 0.05), 0.05, 0, seed=2)
    b = sim.simulate_grasp(scene_file, "robotiq_2f85", top_down(0.35, 0.35, 0.05), 0.05, 0, seed=2)
    assert a["failure_reason"] == "empty" and not a["is_success"]
    assert a == b


def test_bad_arguments_raise_value_error(scene_file):
    with pytest.raises(ValueError, match="lift_height"):
        sim.simulate_grasp(scene_file, "panda", top_down(0, 0, 0.05), 0.05, 0, lift_height=-1.0)
    with pytest.raises(ValueError, match="no_such_knob"):
        sim.simulate_grasp(scene_file, "panda", top_down(0, 0, 0.05), 0.05, 0, no_such_knob=1)
    with pytest.raises(ValueError, match="target"):
        sim.simulate_grasp(scene_file, "panda", top_down(0, 0, 0.05), 0.05, 99)
    with pytest.raises(FileNotFoundError):
        sim.simulate_grasp(scene_file, "no_such_gripper", top_down(0, 0, 0.05), 0.05, 0)


def test_bench_can_grasp_prints_the_peer_json_line():
    args = ["bench", "can-grasp", "--trials", "2", "--warmup", "0", "--label", "t", "--variant", "single"]
    p = subprocess.run([R2S2R, *args], capture_output=True, text=True, check=True)
    line = json.loads(p.stdout.strip().splitlines()[-1])
    assert line["sim"] == "rapier3d" and line["config"] == "t" and line["steps_per_trial"] == 480
    v = line["variants"]["single"]
    assert v["trials"] == 2 and v["successes"] == 2, v
    assert {"median", "min", "max", "mean"} <= set(v["trial_ms"]) and "slip_mm" in v["last_trial"]
