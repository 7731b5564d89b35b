"""The package boundary: typed values across the FFI, stubs that match the extension, the layering
(``r2s2r`` never imports ``r2s2r_agents``), and both wheels installed outside the checkout."""

from __future__ import annotations

import ast
import copy
import os
import pickle
import subprocess
import sys
from pathlib import Path

import pytest
import r2s2r
import r2s2r_agents
from r2s2r import _r2s2r

ROOT = Path(__file__).resolve().parents[1]


def test_stubs_match_the_extension(tmp_path):
    p = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "r2s2r._r2s2r"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={**os.environ, "MYPY_CACHE_DIR": str(tmp_path / "mypy_cache")},
    )
    assert p.returncode == 0, p.stdout[-4000:] + p.stderr[-2000:]
    assert (Path(r2s2r.__file__).parent / "py.typed").exists()


VALUES = [
    _r2s2r.CameraRig("hemisphere", count=4),
    _r2s2r.NoiseModel("kinect"),
    _r2s2r.ObserveParams(noise=_r2s2r.NoiseModel("gamma"), seed=7),
    _r2s2r.GraspConfig(allow_contact=True),
    _r2s2r.LabelConfig(candidates=12, labels={"trials": 2}),
    _r2s2r.RetrievalSource(per_category=3),
]


@pytest.mark.parametrize("value", VALUES, ids=lambda v: type(v).__name__)
def test_values_pickle_and_copy_to_equal_values(value):
    for other in (pickle.loads(pickle.dumps(value)), copy.deepcopy(value), type(value).from_json(value.to_json())):
        assert other == value and type(other) is type(value)
    assert value.replace() == value


def test_values_take_their_defaults_from_the_core():
    c = _r2s2r.LabelConfig()
    assert c.labels == {"trials": _r2s2r.LABEL_TRIALS, "threshold": _r2s2r.LABEL_THRESHOLD}
    assert c.observe["noise"]["kind"] == "kinect"  # labels render their inputs with SimKinect noise
    rig = _r2s2r.CameraRig()
    assert (rig.kind, rig.count) == ("ring", 6) and rig.radius > 0 and rig.height > 0
    assert _r2s2r.ObserveParams().noise == {"kind": "none"}
    assert _r2s2r.TABLE_ID == 65535 and _r2s2r.BACKGROUND_ID == 0


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: _r2s2r.ObserveParams(sead=1), 'unknown field "sead"'),
        (lambda: _r2s2r.LabelConfig(labels={"trails": 3}), 'unknown field "labels.trails"'),
        (lambda: _r2s2r.NoiseModel("perlin"), "noise"),
        (lambda: _r2s2r.CameraRig("dome"), "rig"),
        (lambda: _r2s2r.LabelConfig(candidates="many"), "candidates"),
        (lambda: _r2s2r.GraspConfig(lift_height=float("nan")), "lift_height"),
    ],
)
def test_bad_values_are_one_clear_error(make, message):
    with pytest.raises((ValueError, TypeError), match=message):
        make()


def test_gripper_pickles_as_its_files():
    from r2s2r.sim import load_gripper

    g = load_gripper("panda")
    h = pickle.loads(pickle.dumps(g))
    assert (h.name, h.urdf, h.manifest, h.max_width) == (g.name, g.urdf, g.manifest, g.max_width)


def test_geometry_helpers_agree_with_numpy():
    import numpy as np

    rng = np.random.default_rng(0)
    pts, q = rng.uniform(-1, 1, (500, 3)), rng.uniform(-1, 1, (200, 3))
    idx, dist = _r2s2r.nearest_points(pts, q)
    d2 = ((q[:, None] - pts[None]) ** 2).sum(-1)
    assert (idx == d2.argmin(1)).all() and np.allclose(dist, np.sqrt(d2.min(1)))
    quats = rng.normal(size=(50, 4))
    rot = _r2s2r.quaternions_to_rotations(quats)
    assert np.allclose(rot @ rot.transpose(0, 2, 1), np.eye(3), atol=1e-12)
    back = _r2s2r.rotations_to_quaternions(rot)
    unit = quats / np.linalg.norm(quats, axis=1, keepdims=True)
    assert np.allclose(np.abs((back * unit).sum(1)), 1.0)  # the same rotation, up to sign
    assert (back[:, 3] >= 0).all()
    noisy = rot + rng.normal(scale=1e-4, size=rot.shape)
    fixed = _r2s2r.nearest_rotations(noisy)
    assert np.allclose(fixed @ fixed.transpose(0, 2, 1), np.eye(3), atol=1e-12) and np.allclose(fixed, rot, atol=1e-3)


def python_files(package) -> list[Path]:
    return sorted(Path(package.__file__).parent.rglob("*.py"))


def imported_modules(path: Path) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
    return out


def test_r2s2r_never_imports_the_agents():
    bad = [
        (f.name, m)
        for f in python_files(r2s2r)
        for m in imported_modules(f)
        if m.split(".")[0] in ("r2s2r_agents", "agents", "torch")
    ]
    assert not bad, bad


def test_no_sys_path_edits_outside_the_tests():
    edits = []
    for f in python_files(r2s2r) + python_files(r2s2r_agents):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.Attribute) and node.attr == "path" and getattr(node.value, "id", "") == "sys":
                edits.append(f.name)
    assert not edits, edits


def test_the_agent_verbs_come_from_the_agents_entry_points():
    from importlib.metadata import entry_points

    verbs = {ep.name: ep.value for ep in entry_points(group="r2s2r.cli")}
    assert set(verbs) >= {"train", "evaluate", "experiment", "demo"}
    assert all(v.startswith("r2s2r_agents.") for v in verbs.values())
    models = {ep.name for ep in entry_points(group="r2s2r.occupancy")}
    assert "convonet" in models


WHEEL_CHECK = """
import warnings, sys
warnings.simplefilter("error")
import gymnasium as gym, r2s2r
warnings.simplefilter("default")
from gymnasium.utils.env_checker import check_env
assert "site-packages" in r2s2r.__file__, r2s2r.__file__
env = gym.make("R2S2RGrasp")
check_env(env.unwrapped)
env.reset(seed=0)
import r2s2r_agents
assert "site-packages" in r2s2r_agents.__file__, r2s2r_agents.__file__
print(r2s2r.shipped.scenes())
"""


def test_wheels_install_and_run_outside_the_checkout(tmp_path):
    """Both wheels, built here and installed with their dependencies into a fresh venv outside the
    checkout: the env, the CLI's reconstruct with ConvONet and the quick demo run from the
    installed files alone."""
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV", "PYTHONPATH")}
    wheels = tmp_path / "wheels"
    maturin = Path(sys.executable).parent / "maturin"
    profile = os.environ.get("R2S2R_WHEEL_PROFILE", "wheel")
    subprocess.run(
        [str(maturin), "build", "--profile", profile, "-q", "--out", str(wheels)],
        cwd=ROOT / "bindings", check=True, env={**env, "PYO3_PYTHON": sys.executable},
    )  # fmt: skip
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation", "-w", wheels, "./agents"],
        cwd=ROOT, check=True, env=env,
    )  # fmt: skip
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = venv / "bin" / "python"
    # Dependencies at the project's pinned versions, from pip's cache when it has them.
    subprocess.run(
        [str(py), "-m", "pip", "install", "-q", "-c", ROOT / "requirements.txt", *sorted(wheels.glob("*.whl"))],
        check=True, env=env,
    )  # fmt: skip
    work = tmp_path / "elsewhere"
    work.mkdir()

    def run(*cmd):
        p = subprocess.run([str(c) for c in cmd], cwd=work, capture_output=True, text=True, env=env)
        assert p.returncode == 0, (cmd, p.stdout[-2000:], p.stderr[-3000:])
        return p.stdout

    scenes = Path(run(py, "-c", WHEEL_CHECK).strip().splitlines()[-1])
    assert ROOT not in scenes.parents, scenes
    scene = scenes / "test_0000.json"
    cli = venv / "bin" / "r2s2r"
    run(cli, "observe", scene, "--cameras", "6", "--noise", "kinect", "--seed", "0", "--out", work / "obs.npz")
    run(
        cli, "reconstruct", work / "obs.npz", "--scene", scene, "--method", "convonet", "--out", work / "rep" / "r.json"
    )
    assert (work / "rep" / "r.json").exists()
    out = run(cli, "demo", "--quick", "--out", work / "demo")
    assert (work / "demo" / "report.md").exists() and "CGN" in out


def test_scene_loads_summarises_and_pickles_as_its_path(tmp_path):
    from r2s2r import scenes, shipped

    path = shipped.scenes() / "test_0000.json"
    s = scenes.load(path)
    summary = s.summary()
    assert s.id == summary.id == "test_0000" and len(s) == len(summary.objects) == len(scenes.describe(path)["objects"])
    again = pickle.loads(pickle.dumps(s))
    assert again.summary() == summary
    saved = s.save(tmp_path / "copy")
    assert scenes.describe(saved)["objects"] == summary.to_dict()["objects"]


def test_agent_verbs_without_the_agents_say_how_to_install_them(monkeypatch, capsys):
    import r2s2r.cli as cli

    monkeypatch.setattr(cli, "entry_points", lambda group: [])
    assert cli.main(["demo", "--quick"]) == 2
    assert "pip install r2s2r-agents" in capsys.readouterr().err
    with pytest.raises(ValueError, match="pip install r2s2r-agents"):
        monkeypatch.setattr(r2s2r.reconstruct, "entry_points", lambda group: [])
        r2s2r.reconstruct.occupancy_model()
