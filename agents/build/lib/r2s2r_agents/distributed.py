"""Evaluation episodes as Ray tasks: one task per (scene, seed), the rows in a local run's order.

The scene folder and the checkpoint travel through Ray's object store once, as in
``r2s2r.distributed``'s labelling.
"""

from __future__ import annotations

import os
from pathlib import Path

from r2s2r.distributed import bundle_scene, connect, materialize


def _evaluate_episode(scenes_bundle, network, checkpoint, eval_fields, sid, seed):
    """The Ray task of one evaluation episode: its rows."""
    from r2s2r_agents import evaluate as ev
    from r2s2r_agents import pipeline

    folder = os.path.dirname(materialize(scenes_bundle))
    ck = materialize(checkpoint)
    policy = pipeline.labels_policy(ck) if network == "labels" else pipeline.policy(network, ck)
    args = ev.EvalArgs(**{**eval_fields, "scenes": folder, "scene_ids": [sid], "seeds": [seed], "progress": False})
    return ev.evaluate(policy, args)


def evaluate(network: str, checkpoint: str, eval_args, address: str = "local") -> list[dict]:
    """Rows of ``r2s2r_agents.evaluate.evaluate`` with each (scene, seed) episode a Ray task, in the
    order a local run gives them."""
    from dataclasses import asdict

    from r2s2r_agents.evaluate import scene_objects

    ray = connect(address)
    folder = Path(eval_args.scenes)
    ids = eval_args.scene_ids or sorted(scene_objects(os.fspath(folder)))
    files = {}
    for p in sorted(folder.glob("*.json")):
        files.update(bundle_scene(p)["files"])
    # Any scene file names the folder; the workers need the folder.
    entry = next(n for n in sorted(files) if "/" not in n and n.endswith(".json"))
    scenes_ref = ray.put({"entry": entry, "files": files})
    name = Path(checkpoint).name
    ck_ref = ray.put({"entry": name, "files": {name: Path(checkpoint).read_bytes()}})
    fields = {k: v for k, v in asdict(eval_args).items() if k not in ("scenes", "scene_ids", "seeds", "progress")}
    task = ray.remote(max_retries=3)(_evaluate_episode)
    refs = [task.remote(scenes_ref, network, ck_ref, fields, sid, s) for sid in ids for s in eval_args.seeds]
    return [row for rows in ray.get(refs) for row in rows]
