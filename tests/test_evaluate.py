"""The evaluation's protocol switches reach the simulator."""

from __future__ import annotations

import numpy as np
from r2s2r.label import load_labels


def test_allow_contact_leaves_a_tight_grasp_at_the_grasp_pose_to_the_physics(small_labels):
    from r2s2r.envs._core import scene_dir
    from r2s2r_agents import evaluate as ev

    d = load_labels(small_labels)
    # A wide top-down positive, closed to 5 mm under its contact distance (the 2 cm margin
    # included): the open fingers overlap the object at the grasp pose, not 5 cm above it.
    wide = np.flatnonzero(d["labels"].astype(bool) & (d["widths"] > 0.04) & (d["approach"][:, 2] < -0.95))
    assert len(wide), "test_0000 has no wide top-down positive"
    i = int(wide[0])
    grasp = {
        "poses": d["poses"][i : i + 1].astype(np.float64),
        "widths": np.array([d["widths"][i] - 0.025]),
        "scores": np.ones(1),
        "object_ids": np.array([int(d["object_ids"][i]) + 1]),
    }
    reasons = {}
    for allow in (False, True):
        args = ev.EvalArgs(
            scenes=scene_dir("default"), scene_ids=["test_0000"], allow_contact=allow, num_envs=1, progress=False
        )
        rows = [r for r in ev.evaluate(lambda obs: grasp, args) if r["failure_reason"] != "no_grasp"]
        assert len(rows) == 1, rows
        reasons[allow] = rows[0]["failure_reason"]
    assert reasons[False] == "collision_on_approach", reasons
    assert reasons[True] != "collision_on_approach", reasons
