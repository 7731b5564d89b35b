"""Grasp labels by physics: candidates sampled on a scene or replica, K noisy trials each.

A candidate is positive when its mean success over ``trials`` executions with planner noise is
at least ``threshold`` (``r2s2r.LABEL_THRESHOLD``, the paper's 0.7; ``trials=1`` is its one-trial
ablation). The result is one ``.npz`` per scene; :func:`load_labels` reads it. An interrupted
run (Ctrl-C) keeps its finished chunks in ``OUT.partial/`` and resumes from them when run again
with the same inputs.

Arrays of a label file (N candidates, K trials):

| key | shape, dtype | meaning |
|---|---|---|
| ``poses`` | (N,4,4) f8 | grasp frame: origin at the TCP, z approach, x closing |
| ``widths`` | (N,) f8 | opening, m |
| ``contacts`` | (N,2,3) f8 | the two finger contacts (Contact-GraspNet's contact is ``[:,0]``) |
| ``approach``, ``baseline`` | (N,3) f8 | Contact-GraspNet's a and b |
| ``object_ids`` | (N,) i8 | index of the object in the scene |
| ``samplers`` | (N,) u1 | 0 antipodal, 1 VGN-style |
| ``labels`` | (N,) u1 | 1 = positive |
| ``mean_success`` | (N,) f4 | successes / K |
| ``trial_success``, ``trial_reasons`` | (N,K) u1 | every trial; reasons index ``reason_names`` |
| ``cloud_points``, ``cloud_ids`` | (M,3) f4, (M,) u2 | fused cloud rendered from the scene (CGN input) |
| ``tsdf``, ``tsdf_origin``, ``tsdf_voxel_size`` | (40,40,40) f4 | VGN input over the workspace |
| ``object_tsdfs``, ``object_tsdf_origins`` | (n,40,40,40) f4 | one grid per object, centred on it |
| ``scene_id``, ``method``, ``source_scene``, ``gripper``, ``config``, ``seed`` | scalars | provenance |
"""

from __future__ import annotations

import json
import os

import numpy as np

from r2s2r import _r2s2r
from r2s2r._r2s2r import CameraRig, Gripper, LabelConfig, NoiseModel
from r2s2r.sim import load_gripper

SAMPLERS = {"antipodal": ["antipodal"], "vgn": ["vgn"], "mixed": ["antipodal", "vgn"]}


def label_config(
    candidates: int | None = None,
    trials: int | None = None,
    threshold: float | None = None,
    sampler: str = "antipodal",
    cameras: int | None = None,
    noise: str | None = None,
    level: float | None = None,
    chunk: int | None = None,
    **trial,
) -> LabelConfig:
    """The :class:`LabelConfig` of these settings, the core's defaults for those left out
    (1000 candidates, ``LABEL_TRIALS`` trials, ``LABEL_THRESHOLD``, the default rig of 6
    cameras with SimKinect noise); ``trial`` holds ``GraspConfig`` fields (``lift_height``,
    ``planner={"noise_scale": 0}``, ...)."""
    if sampler not in SAMPLERS:
        raise ValueError(f"sampler: {sampler!r} is not one of {sorted(SAMPLERS)}")
    config = LabelConfig()
    labels = {k: v for k, v in (("trials", trials), ("threshold", threshold)) if v is not None}
    observe = config.observe
    if cameras is not None:
        observe["rig"] = CameraRig(count=int(cameras)).to_dict()
    if noise is not None:
        observe["noise"] = NoiseModel(noise).to_dict()
    if level is not None:
        observe["level"] = float(level)
    top = {k: v for k, v in (("candidates", candidates), ("chunk", chunk)) if v is not None}
    return config.replace(labels=labels, sampling={"samplers": SAMPLERS[sampler]}, observe=observe, trial=trial, **top)


def label(
    scene: str | os.PathLike,
    out: str | os.PathLike,
    gripper: str | os.PathLike | Gripper = "panda",
    seed: int = 0,
    progress: bool = True,
    ray: str | None = None,
    config: LabelConfig | None = None,
    **settings,
) -> dict:
    """Label ``scene`` (a scene or replica JSON) with ``gripper`` and write ``out`` (.npz).

    ``config`` is a :class:`LabelConfig`, or ``settings`` are those of :func:`label_config`.
    With ``ray`` (``"local"``, ``"auto"`` or a cluster address) the chunks run as Ray tasks and
    the file has the same bytes. Returns the :class:`LabelReport` as a dict: candidates,
    positives, counts per trial outcome, seconds and milliseconds per labelled grasp.
    """
    g = load_gripper(gripper)
    if config is None:
        config = label_config(**settings)
    elif settings:
        raise ValueError(f"label: give config or settings, not both (settings {sorted(settings)})")
    if ray is not None:
        from r2s2r import distributed

        return distributed.label(scene, out, g, config, int(seed), address=ray, progress=progress)
    return _r2s2r.label_scene(os.fspath(scene), g, config, int(seed), os.fspath(out), bool(progress)).to_dict()


def load_labels(path: str | os.PathLike) -> dict:
    """The arrays of a label file as numpy, with the string entries as ``str`` and ``config``
    parsed from JSON."""
    with np.load(os.fspath(path), allow_pickle=False) as z:
        data = {k: z[k] for k in z.files}
    version = int(data.get("format_version", -1))
    if version != 1:
        raise ValueError(f"{os.fspath(path)}: field format_version: value {version}: expected 1 (an r2s2r label file)")
    for key in ("scene_id", "method", "source_scene", "gripper"):
        data[key] = str(data[key])
    data["config"] = json.loads(str(data["config"]))
    data["reason_names"] = [str(s) for s in data["reason_names"]]
    return data
