"""The Real2Sim2Real loop as cached stages: replica, labels, trained network, policy.

Every stage writes its result under a work directory at a path named by the hash of its
inputs (file bytes and settings), so a rerun, or a second experiment that needs the same
replica or labels, reuses it instead of recomputing. Results appear whole or not at all: the
stages below write atomically.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import json
import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field

from r2s2r_agents.progress import lines_only
from r2s2r_agents.report import write_atomic

#: Replica methods: ``gt`` labels the original scene itself (the paper's ground-truth baseline).
METHODS = ("gt", "convonet", "retrieval", "hull")


def content_key(*parts) -> str:
    """A short hash of file contents (paths that exist) and JSON-able settings."""
    h = hashlib.sha256()
    for p in parts:
        if isinstance(p, str | os.PathLike) and os.path.isfile(p):
            with open(p, "rb") as f:
                h.update(f.read())
        else:
            h.update(json.dumps(p, sort_keys=True, default=str).encode())
    return h.hexdigest()[:16]


@functools.cache
def code_key(*packages: str) -> str:
    """A hash of the code a stage runs: the ``agents`` packages' sources and the compiled
    ``r2s2r`` extension, so that a cached result made by older code is not reused."""
    import r2s2r._r2s2r as core

    here = os.path.dirname(os.path.abspath(__file__))
    files = [core.__file__]
    for name in packages:
        folder = os.path.join(here, name)
        files += sorted(os.path.join(folder, f) for f in os.listdir(folder) if f.endswith(".py"))
    return content_key(*files)


@dataclass
class LabelSettings:
    """How a replica is labelled (the paper: K noisy trials, positive at mean success >= 0.7)."""

    candidates: int = 1000
    trials: int = 5
    threshold: float = 0.7
    gripper: str = "panda"
    seed: int = 0


@dataclass
class Work:
    """A work directory and the shared objects the stages reuse (the ConvONet model)."""

    root: str
    checkpoint: str | None = None
    progress: bool = True
    #: Run labelling chunks as Ray tasks (``local``, ``auto`` or an address); None is local.
    ray: str | None = None
    _model: object = field(default=None, repr=False)

    def path(self, *parts: str) -> str:
        """A path under the work directory, its folder created."""
        p = os.path.join(self.root, *parts)
        os.makedirs(os.path.dirname(p), exist_ok=True)
        return p

    def model(self):
        """The ConvONet occupancy model, loaded once."""
        if self._model is None:
            from r2s2r import reconstruct

            self._model = reconstruct.occupancy_model(self.checkpoint)
        return self._model


def replica(work: Work, scene: str, method: str, seed: int = 0, train_scenes: str | None = None) -> str:
    """The replica of ``scene`` by ``method`` (a scene JSON path); ``gt`` is the scene itself."""
    from r2s2r import reconstruct

    if method not in METHODS:
        raise ValueError(f"method: unknown value {method!r} (expected one of {', '.join(METHODS)})")
    if method == "gt":
        return scene
    key = content_key(
        scene, method, seed, train_scenes, work.checkpoint if method == "convonet" else None, code_key("convonet")
    )
    name = os.path.splitext(os.path.basename(scene))[0]
    folder = work.path("replicas", method, f"{name}-{key}", "")
    done = os.path.join(folder, "replica.json")
    if not os.path.exists(done):
        r = reconstruct.reconstruct(
            scene,
            folder,
            method=method,
            model=work.model() if method == "convonet" else None,
            train_scenes=train_scenes,
            cache_dir=work.path("cache", ""),
            seed=seed,
        )
        write_atomic(done, json.dumps({"replica": os.path.relpath(r["replica"], folder), "notes": r["notes"]}))
    with open(done) as f:
        return os.path.join(folder, json.load(f)["replica"])


def labels(work: Work, scene: str, settings: LabelSettings) -> str:
    """The label file of ``scene`` (a scene or replica JSON) under ``settings``."""
    from r2s2r.label import label

    key = content_key(scene, asdict(settings), code_key())
    name = os.path.splitext(os.path.basename(scene))[0]
    out = work.path("labels", f"{name}-{key}.npz")
    if not os.path.exists(out):
        label(
            scene,
            out,
            gripper=settings.gripper,
            seed=settings.seed,
            progress=work.progress,
            candidates=settings.candidates,
            trials=settings.trials,
            threshold=settings.threshold,
            ray=work.ray,
        )
    return out


#: Training settings of our short CPU schedules, under any the caller gives. VGN: a larger step
#: than its 3e-4, and, with the all-voxel loss, positives weighted 50x: with one scene's few
#: hundred positives among 64 000 voxels per grid, the unweighted loss ranked nothing within a
#: few hundred steps (agents/README.md has the measurements).
SHORT_SCHEDULE = {"cgn": {}, "vgn": {"lr": 1e-3, "pos_weight": 50.0}}


def train(work: Work, network: str, label_files: list[str], **train_args) -> str:
    """A checkpoint of ``network`` (``cgn`` or ``vgn``) trained on ``label_files``."""
    trainer_module = trainer(network)
    train_args = {**SHORT_SCHEDULE.get(network, {}), **train_args}
    if network == "vgn" and not train_args.get("negatives", True):
        train_args["pos_weight"] = 1.0  # the sparse loss sees annotated voxels only, already balanced
    key = content_key(*sorted(label_files), network, train_args, code_key(network))
    out = work.path("checkpoints", f"{network}-{key}.pt")
    if not os.path.exists(out):
        trainer_module.train(trainer_module.TrainArgs(labels=list(label_files), out=out, **train_args))
    return out


def train_side_by_side(work: Work, jobs: list[tuple[str, list[str], dict]]) -> list[tuple[str, float]]:
    """The checkpoints of several ``(network, label_files, train_args)`` trainings, each with the
    seconds it took, as many at once as there are cores.

    Each runs in its own process, single-threaded as :func:`train` always runs (so a seed gives
    the same checkpoint bytes, side by side or not): one after the other they leave all but one
    core idle. Checkpoints already in the work directory cost nothing.
    """
    workers = min(len(jobs), os.cpu_count() or 1)
    if workers <= 1:
        return [_timed_train(work.root, *job) for job in jobs]
    # spawn, not fork: the parent may hold torch's and rayon's thread pools.
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=lines_only) as pool:
        futures = [pool.submit(_timed_train, work.root, *job) for job in jobs]
        return [f.result() for f in futures]


def _timed_train(root: str, network: str, label_files: list[str], train_args: dict) -> tuple[str, float]:
    t = time.perf_counter()
    checkpoint = train(Work(root), network, list(label_files), **train_args)
    return checkpoint, time.perf_counter() - t


#: Which networks' grasps go through the planner's collision filter (`r2s2r.sim.cloud_collisions`
#: on the observed cloud): the paper plans CGN's grasps with MPlib around the observation, and
#: executes VGN's as VGN's protocol does, without. On test_0000 with SimKinect noise the filter
#: (4 mm voxels, 5 points) caught 7 of 7 labelled grasps that collided and dropped 16 of 44
#: positives: noise puts points inside fingers that clear the surface by millimetres.
PLANNED = {"cgn": True, "vgn": False, "labels": False}


def policy(network: str, checkpoint: str, **predict_args):
    """The grasp policy of a trained checkpoint: observation in, scored grasps out."""
    inference = _inference(network)
    model = inference.load(checkpoint)
    return lambda obs: inference.predict_observation(model, obs, **predict_args)


def labels_policy(label_file: str):
    """The labels themselves as a policy: every candidate, scored by its mean success. Executed
    in the original scene, it measures how well the replica's labels transfer with no network."""
    from r2s2r.label import load_labels

    d = load_labels(label_file)
    pred = {"poses": d["poses"], "widths": d["widths"], "scores": d["mean_success"], "object_ids": d["object_ids"] + 1}
    return lambda obs: pred


def _module(network: str, name: str):
    # importlib, not `import r2s2r_agents.cgn.train as t`: the packages re-export functions named
    # like their modules (agents.cgn.train is the function there).
    if network not in ("cgn", "vgn"):
        raise ValueError(f"network: unknown value {network!r} (expected cgn or vgn)")
    return importlib.import_module(f"r2s2r_agents.{network}.{name}")


def trainer(network: str):
    """The training module of ``network`` (``cgn`` or ``vgn``): its ``TrainArgs`` and ``train``."""
    return _module(network, "train")


def _inference(network: str):
    return _module(network, "inference")
