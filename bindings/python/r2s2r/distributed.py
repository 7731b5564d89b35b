"""Scale-out on Ray: labelling chunks as Ray tasks (``r2s2r_agents.distributed`` adds evaluation
episodes on top of the same helpers).

Ray is an optional extra (``pip install 'r2s2r[ray]'``); without it everything runs locally
and ``--ray`` says how to install it. The driver samples a scene's candidates once (Rust
``LabelPlan``), puts the scene (JSON and meshes) and the gripper (URDF folder) into Ray's
object store once, and submits one task per chunk of candidates. Each task runs that chunk's
trials (Rust ``label_trials``) and returns its reason codes; the driver saves each chunk as it
arrives, so an interrupted run resumes from what was gathered, and a task that dies is retried
by Ray. Trial seeds depend only on the run's seed and the candidate's index, so the label file
is byte-identical to a local run's, whatever the number of workers.

On a cluster: start Ray on every node (``ray start --head`` on one, ``ray start
--address=HEAD:6379`` on the others, each with this package installed) and pass
``--ray auto`` on the head, or ``--ray HEAD:6379`` from elsewhere.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import sys
import tempfile
from pathlib import Path

from r2s2r import _r2s2r

#: What ``--ray`` accepts besides an address.
MODES = ("local", "auto")
#: Each task runs its trials on one thread: Ray already runs one task per CPU.
WORKER_ENV = {"env_vars": {"RAYON_NUM_THREADS": "1"}}


def require_ray():
    """The ``ray`` module, or an ImportError that says how to install it."""
    try:
        import ray
    except ImportError as e:
        raise ImportError(
            "--ray needs Ray, an optional extra: pip install 'r2s2r[ray]' (or pip install ray==2.60.0)"
        ) from e
    return ray


def connect(address: str, num_cpus: int | None = None):
    """Connects to Ray: ``local`` starts a cluster on this machine, ``auto`` joins the running
    one, anything else is a cluster address."""
    ray = require_ray()
    if not ray.is_initialized():
        if address == "local":
            ray.init(num_cpus=num_cpus or os.cpu_count(), include_dashboard=False, log_to_driver=False)
        else:
            ray.init(address=address, log_to_driver=False)
    return ray


def bundle_scene(scene: str | os.PathLike) -> dict:
    """A scene file and the mesh files it references, as bytes (one object-store entry)."""
    scene = Path(scene)
    text = scene.read_bytes()
    data = json.loads(text)
    files = {scene.name: text}
    for o in data.get("objects", []):
        for key in ("mesh", "parts"):
            rel = o.get(key) if isinstance(o, dict) else None
            if rel:
                files[rel] = (scene.parent / rel).read_bytes()
    return {"entry": scene.name, "files": files}


def bundle_folder(folder: str | os.PathLike, entry: str) -> dict:
    """Every file under ``folder`` (a gripper: URDF, manifest, meshes) as bytes."""
    folder = Path(folder)
    files = {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}
    return {"entry": entry, "files": files}


def materialize(bundle: dict) -> str:
    """Writes a bundle once per machine, under a folder named by its content; returns the path
    of its entry file."""
    h = hashlib.sha256()
    for name in sorted(bundle["files"]):
        h.update(name.encode())
        h.update(bundle["files"][name])
    root = Path(tempfile.gettempdir()) / "r2s2r-ray" / h.hexdigest()[:20]
    if not root.exists():
        root.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(dir=root.parent))
        for name, data in bundle["files"].items():
            p = tmp / name
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_bytes(data)
        try:
            os.rename(tmp, root)
        except OSError:
            shutil.rmtree(tmp)  # another task on this machine got there first, with the same bytes
    return os.fspath(root / bundle["entry"])


def _label_chunk(scene, gripper, config, seed, candidates, first, fail_marker=None):
    """The Ray task: materialize the scene and gripper, run the chunk's trials, return codes."""
    if fail_marker is not None and not os.path.exists(fail_marker):
        # Test hook: the first attempt of this task dies like a killed worker, once.
        Path(fail_marker).write_text("killed once\n")
        os._exit(1)
    scene_path = materialize(scene)
    urdf = materialize(gripper["files"])
    root = os.path.dirname(urdf)
    g = _r2s2r.Gripper(urdf, os.path.join(root, gripper["manifest"]), root)
    return _r2s2r.label_trials(scene_path, g, config, int(seed), candidates, int(first))


def label(
    scene: str | os.PathLike,
    out: str | os.PathLike,
    gripper: _r2s2r.Gripper,
    config: _r2s2r.LabelConfig,
    seed: int,
    address: str = "local",
    progress: bool = True,
    fail_once: tuple[int, str] | None = None,
) -> dict:
    """Labels ``scene`` with its chunks as Ray tasks and writes ``out`` as a local run would.

    ``fail_once=(chunk, marker)`` (tests only): that chunk's first attempt kills its worker,
    leaving the file ``marker`` as the record that it did."""
    ray = connect(address)
    plan = _r2s2r.LabelPlan(os.fspath(scene), gripper, config, int(seed), os.fspath(out))
    missing = plan.missing()
    if missing:
        scene_ref = ray.put(bundle_scene(scene))
        root = os.fspath(gripper.package_root or os.path.dirname(gripper.urdf))
        files = bundle_folder(root, os.path.relpath(gripper.urdf, root))
        gripper_ref = ray.put({"files": files, "manifest": os.path.relpath(gripper.manifest, root)})
        task = ray.remote(max_retries=3, runtime_env=WORKER_ENV)(_label_chunk)
        pending = {}
        for index, start, end in missing:
            fm = fail_once[1] if fail_once is not None and index == fail_once[0] else None
            ref = task.remote(scene_ref, gripper_ref, config, seed, plan.candidates(start, end), start, fm)
            pending[ref] = index
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                plan.accept(pending.pop(ref), ray.get(ref))
            if progress:
                d, n = plan.progress()
                print(f"\r  labelling on Ray [{d}/{n}]", end="", file=sys.stderr, flush=True)
        if progress:
            print(file=sys.stderr)
    return plan.finish().to_dict()
