"""Meaning, not only syntax: scenes whose numbers or poses are physically wrong, URDFs with
non-finite origins or bad inertia, observations with NaN depth or of another scene, malformed
checkpoints, training settings that cannot train, reconstruction that would fall back silently,
and Gymnasium keyword arguments out of range."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
from corpus import REPO, Case, copy_scene, scene_with

SHIPPED = REPO / "scenes" / "default"
SCENE = SHIPPED / "test_0000.json"
PANDA = REPO / "scenes" / "grippers" / "panda"
FAST_LABEL = ["--candidates", "5", "--trials", "1"]


#: Verbs that load a scene: the argv after the scene's path, and the output that must not appear.
SCENE_VERBS = {
    "info": (["scenes", "info"], [], None),
    "observe": (["observe"], ["--out", "{d}/obs.npz"], "obs.npz"),
    "label": (["label"], FAST_LABEL + ["--out", "{d}/l.npz"], "l.npz"),
}


def scene_cases(what: str, edit, expect: str, row: str = "wrong-result", verbs=tuple(SCENE_VERBS)) -> list[Case]:
    out = []
    for verb in verbs:
        head, tail, written = SCENE_VERBS[verb]
        out.append(
            Case(
                name=f"meaning/scene-{what}/{verb}",
                row=row,
                argv=head + ["{d}/src/test_0000.json"] + tail,
                setup=scene_with(edit),
                expect=expect,
                out=written,
            )
        )
    return out


def set_table(key, value):
    def edit(s):
        s["table"][key] = value

    return edit


def set_object(index, key, value):
    def edit(s):
        s["objects"][index][key] = value

    return edit


def set_position(index, axis, value):
    def edit(s):
        s["objects"][index]["pose"]["position"][axis] = value

    return edit


def set_quaternion(index, q):
    def edit(s):
        s["objects"][index]["pose"]["quaternion"] = q

    return edit


def copy_pose(src, dst):
    def edit(s):
        s["objects"][dst]["pose"] = json.loads(json.dumps(s["objects"][src]["pose"]))

    return edit


def many_objects(n):
    def edit(s):
        s["objects"] = [dict(s["objects"][i % len(s["objects"])]) for i in range(n)]

    return edit


CASES: list[Case] = []
F = r"test_0000\.json.*field "

# --- scenes: the table ------------------------------------------------------------------------
for v in (-1, 0, 1e308, 50):
    CASES += scene_cases(f"table-friction-{v:g}", set_table("friction", v), F + r"table\.friction: value")
for v in ([1e308, 0.5], [0, 0.5], [-1, 0.5], [0.01, 0.5], [100, 100]):
    tag = "x".join(f"{x:g}" for x in v)
    CASES += scene_cases(f"table-half-extents-{tag}", set_table("half_extents", v), F + r"table\.half_extents: value")
CASES += scene_cases("table-friction-nan", set_table("friction", math.nan), r"test_0000\.json.*\(json\)", "unclear")

# --- scenes: object materials -----------------------------------------------------------------
for k in (0, 5):
    for v in (-1, 0, 1e308, 1e-9, 1000):
        CASES += scene_cases(f"mass-{v:g}-object-{k}", set_object(k, "mass", v), F + rf"objects\[{k}\]\.mass: value")
for v in (-1, 0, 1e308, 10):
    CASES += scene_cases(f"friction-{v:g}", set_object(2, "friction", v), F + r"objects\[2\]\.friction: value")

# --- scenes: poses ----------------------------------------------------------------------------
INSIDE = F + r"objects\[\d+\]\.pose: object \S+ starts [\d.]+ mm inside the table"
CASES += scene_cases("below-the-table", set_position(1, 2, -0.05), INSIDE)
CASES += scene_cases("sunk-3mm", set_position(1, 2, -0.003), INSIDE, verbs=("info",))
# The mug turned upside down into the table panicked rapier (`stale ContactRef manifold ordinal`).
MUG = next(i for i, o in enumerate(json.loads(SCENE.read_text())["objects"]) if o["category"] == "mug")
CASES += scene_cases("mug-upside-down-into-the-table", set_quaternion(MUG, [1.0, 0.0, 0.0, 0.0]), INSIDE, "panic")
CASES += scene_cases("tipped-into-the-table", set_quaternion(3, [0.7071068, 0.0, 0.0, 0.7071068]), INSIDE)
FLOATS = F + r"objects\[\d+\]\.pose: object \S+ floats"
CASES += scene_cases("floating-30cm", set_position(4, 2, 0.3), FLOATS)
CASES += scene_cases("floating-2cm", set_position(4, 2, 0.02), FLOATS, verbs=("info",))
OFF = F + r"objects\[\d+\]\.pose: object \S+ is centred at .* off the table"
CASES += scene_cases("off-the-table", set_position(0, 0, 3.0), OFF)
CASES += scene_cases("far-away-1e308", set_position(0, 1, 1e308), OFF, verbs=("info", "label"))
CASES += scene_cases("same-place", copy_pose(0, 1), F + r"objects\[1\]\.pose: object \S+ is [\d.]+ mm inside object")
CASES += scene_cases("pose-non-unit-quaternion", set_quaternion(0, [0, 0, 0, 2]), F + r"objects\[0\]\.pose", "unclear")
CASES += scene_cases("pose-zero-quaternion", set_quaternion(0, [0, 0, 0, 0]), F + r"objects\[0\]\.pose", "unclear")
CASES += scene_cases("pose-inf", set_position(0, 2, math.inf), r"test_0000\.json.*\(json\)", "unclear", ("info",))

# --- scenes: count ----------------------------------------------------------------------------
CASES += scene_cases("10000-objects", many_objects(10_000), F + r"objects: 10000 objects, more than the 100", "crash")


# --- URDFs ------------------------------------------------------------------------------------
def gripper_with(edit_urdf=None, edit_manifest=None):
    """A copy of the shipped Panda in ``d/g`` with text replacements in its URDF or manifest."""

    def setup(d: Path):
        shutil.copytree(PANDA, d / "g")
        for name, edit in (("panda_hand.urdf", edit_urdf), ("manifest.json", edit_manifest)):
            if edit:
                p = d / "g" / name
                text = p.read_text()
                new = edit(text)
                assert new != text, f"the edit of {name} changed nothing"
                p.write_text(new)

    return setup


URDF_TEXT = (PANDA / "panda_hand.urdf").read_text()


def replace_nth(old, new, n=0):
    def edit(text):
        parts = text.split(old)
        assert len(parts) > n + 1, old
        return old.join(parts[: n + 1]) + new + old.join(parts[n + 1 :])

    return edit


def first_joint_origin(value):
    """Replace the first <origin .../> after the first moving joint with ``value``."""

    def edit(text):
        at = text.index('type="prismatic"')
        start = text.index("<origin", at)
        end = text.index("/>", start) + 2
        return text[:start] + value + text[end:]

    return edit


def first_inertia(value):
    def edit(text):
        start = text.index("<inertia ")
        end = text.index("/>", start) + 2
        return text[:start] + value + text[end:]

    return edit


GRIPPER_VERBS = {
    "label": (["label", "{d}/src/test_0000.json", "--gripper", "{d}/g"] + FAST_LABEL + ["--out", "{d}/l.npz"], "l.npz"),
    "show": (["grippers", "show", "{d}/g", "--out", "{d}/g.png"], "g.png"),
}


def gripper_cases(what, setup_gripper, expect, row="wrong-result"):
    out = []
    for verb, (argv, written) in GRIPPER_VERBS.items():

        def setup(d, setup_gripper=setup_gripper, verb=verb):
            setup_gripper(d)
            if verb == "label":
                copy_scene(d)

        out.append(
            Case(name=f"meaning/urdf-{what}/{verb}", row=row, argv=argv, setup=setup, expect=expect, out=written)
        )
    return out


U = r"panda_hand\.urdf.*"
for tag, origin in (
    ("xyz-inf", '<origin xyz="0 0 inf" rpy="0 0 0"/>'),
    ("xyz-nan", '<origin xyz="nan 0 0" rpy="0 0 0"/>'),
    ("xyz-1e300", '<origin xyz="0 0 1e300" rpy="0 0 0"/>'),
    ("rpy-inf", '<origin xyz="0 0 0.05" rpy="0 inf 0"/>'),
    ("xyz-minus-inf", '<origin xyz="0 -inf 0" rpy="0 0 0"/>'),
):
    row = "panic" if tag == "xyz-inf" else "wrong-result"
    CASES += gripper_cases(
        f"joint-origin-{tag}", gripper_with(first_joint_origin(origin)), U + r"<origin>.*finite", row
    )
for tag, inertia in (
    ("nan", '<inertia ixx="nan" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/>'),
    ("negative", '<inertia ixx="-1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/>'),
    ("not-positive-definite", '<inertia ixx="1e-3" ixy="1" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/>'),
    ("zero", '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>'),
    ("inf", '<inertia ixx="inf" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/>'),
):
    CASES += gripper_cases(f"inertia-{tag}", gripper_with(first_inertia(inertia)), U + r"<inertia>.*positive definite")
CASES += gripper_cases(
    "mass-1e308", gripper_with(replace_nth('<mass value="', '<mass value="1e308" x="')), U + r"<mass value>.*must be in"
)
CASES += gripper_cases(
    "collision-origin-nan",
    gripper_with(lambda t: t.replace('<origin xyz="0 0 0.029"/>', '<origin xyz="nan 0 0.029"/>', 1)),
    U + r"<collision><origin>.*finite",
)
for field, value in (("open_value", "0.06"), ("closed_value", "-0.01")):
    CASES += gripper_cases(
        f"manifest-{field}-outside-limits",
        gripper_with(edit_manifest=lambda t, f=field, v=value: _set_json(t, f, float(v))),
        rf"manifest\.json.*field {field}: value {value}.*outside its limits",
    )


def _set_json(text, field, value):
    d = json.loads(text)
    d[field] = value
    return json.dumps(d)


# --- observations -----------------------------------------------------------------------------
def observation(d: Path, depth_value=0.5, scene_id="test_0000", masks_value=1, version=1, name="obs.npz"):
    """A small one-view observation npz: a camera 1 m above the table centre, looking down."""
    h, w = 48, 64
    depth = np.full((1, h, w), depth_value, dtype=np.float32)
    masks = np.full((1, h, w), masks_value, dtype=np.uint16)
    k = np.array([[[50.0, 0, 31.5], [0, 50.0, 23.5], [0, 0, 1]]])
    t = np.array([[[1.0, 0, 0, 0], [0, -1.0, 0, 0], [0, 0, -1.0, 1.0], [0, 0, 0, 1]]])
    arrays = {"format_version": np.array(version, dtype=np.int64), "depth": depth, "masks": masks}
    arrays |= {"intrinsics": k, "extrinsics": t}
    if scene_id is not None:
        arrays["scene"] = np.array(scene_id)
    np.savez(d / name, **arrays)


def obs_cases(what, expect, row="wrong-result", methods=("hull", "gt", "retrieval"), **kw):
    out = []
    for method in methods:

        def setup(d, kw=kw):
            copy_scene(d)
            observation(d, **kw)

        out.append(
            Case(
                name=f"meaning/observation-{what}/{method}",
                row=row,
                argv=["reconstruct", "{d}/obs.npz", "--scene", "{d}/src/test_0000.json", "--method", method]
                + ["--out", "{d}/r/replica.json"],
                setup=setup,
                expect=expect,
                out="r",
            )
        )
    return out


DEPTH = r"obs\.npz.*depth: view 0, pixel \(row 0, column 0\): value"
for tag, v in (("nan", math.nan), ("inf", math.inf), ("negative", -1.0), ("minus-inf", -math.inf)):
    CASES += obs_cases(f"depth-{tag}", DEPTH, depth_value=v)
CASES += obs_cases("of-another-scene", r'observation is of scene "test_0001", not of "test_0000"', scene_id="test_0001")
CASES += obs_cases(
    "mask-ids-of-another-scene", r"instance id 40, but scene .* has \d+ objects", scene_id=None, masks_value=40
)
CASES += obs_cases("format-version-2", r"obs\.npz.*format_version", "unclear", methods=("hull",), version=2)

# --- reconstruction that would fall back silently ----------------------------------------------
for v in ("nan", "inf", "0", "1", "-0.5", "1.5"):
    CASES.append(
        Case(
            name=f"meaning/reconstruct-threshold-{v}",
            row="wrong-result",
            argv=["reconstruct", "{d}/obs.npz", "--scene", "{d}/src/test_0000.json", "--method", "convonet"]
            + ["--threshold", v, "--out", "{d}/r/replica.json"],
            setup=lambda d: (copy_scene(d), observation(d)),
            expect=r"threshold",
            out="r",
            timeout=60,
        )
    )


# --- checkpoints --------------------------------------------------------------------------------
def bad_checkpoints():
    """Name to a function ``(path, network)`` writing a malformed checkpoint of that network."""
    import torch

    def good(network):
        from r2s2r_agents.cgn.model import CGNConfig
        from r2s2r_agents.convonet.model import ConvONetConfig
        from r2s2r_agents.vgn.model import VGNConfig

        cfg = {"convonet": ConvONetConfig, "vgn": VGNConfig, "cgn": CGNConfig}[network]().to_dict()
        fmt = {"vgn": {"format": "r2s2r-vgn", "version": 1}, "cgn": {"format": "r2s2r-cgn", "version": 1}}
        return {**fmt.get(network, {}), "config": cfg, "state_dict": {}}

    def write(obj):
        return lambda path, network: torch.save(obj(network) if callable(obj) else obj, path)

    def with_config(field, value):
        def make(network):
            c = good(network)
            c["config"][field] = value
            return c

        return make

    def truncated(path, network):
        torch.save(good(network), path)
        data = Path(path).read_bytes()
        Path(path).write_bytes(data[: len(data) // 2])

    big = {"convonet": "hidden", "vgn": "resolution", "cgn": "head_hidden"}
    return {
        "not-a-zip": lambda p, n: Path(p).write_bytes(b"not a checkpoint"),
        "empty": lambda p, n: Path(p).write_bytes(b""),
        "truncated": truncated,
        "a-list": write([1, 2, 3]),
        "no-config": write(lambda n: {k: v for k, v in good(n).items() if k != "config"}),
        "huge-config": lambda p, n: write(with_config(big[n], 200_000))(p, n),
        "negative-config": lambda p, n: write(with_config(big[n], -1))(p, n),
        "unknown-config-field": write(with_config("layers", 3)),
        "wrong-weights": write(lambda n: {**good(n), "state_dict": {"w": torch.zeros(1)}}),
    }


def load_checkpoint(network):
    def call(d: Path):
        from r2s2r_agents.cgn import inference as cgn
        from r2s2r_agents.convonet import occupancy
        from r2s2r_agents.vgn import inference as vgn

        return {"convonet": occupancy.load, "vgn": vgn.load, "cgn": cgn.load}[network](d / "bad.pt")

    return call


def write_checkpoint(network, name):
    return lambda d: bad_checkpoints()[name](d / "bad.pt", network)


_CKPT_EXPECT = {
    "not-a-zip": r"bad\.pt: not a readable torch checkpoint",
    "empty": r"bad\.pt: not a readable torch checkpoint",
    "truncated": r"bad\.pt: not a readable torch checkpoint",
    "a-list": r"bad\.pt: field \(top level\): a list",
    "no-config": r"bad\.pt: field config: missing",
    "huge-config": r"bad\.pt: field config\.\w+: value 200000",
    "negative-config": r"bad\.pt: field config\.\w+: value -1",
    "unknown-config-field": r"bad\.pt: field config\.'layers'",
    "wrong-weights": r"bad\.pt: field state_dict",
}
for network in ("convonet", "vgn", "cgn"):
    for name, expect in _CKPT_EXPECT.items():
        row = "crash" if name == "huge-config" else "unclear"
        CASES.append(
            Case(
                name=f"meaning/checkpoint-{network}-{name}",
                row=row,
                call=load_checkpoint(network),
                setup=write_checkpoint(network, name),
                expect=expect,
            )
        )


def _ckpt_setup(name):
    def setup(d: Path):
        copy_scene(d)
        observation(d)
        bad_checkpoints()[name](d / "bad.pt", "convonet")

    return setup


for name, expect in _CKPT_EXPECT.items():
    CASES.append(
        Case(
            name=f"meaning/checkpoint-cli-{name}",
            row="unclear",
            argv=["reconstruct", "{d}/obs.npz", "--scene", "{d}/src/test_0000.json", "--method", "convonet"]
            + ["--checkpoint", "{d}/bad.pt", "--out", "{d}/r/replica.json"],
            setup=_ckpt_setup(name),
            expect=expect,
            out="r",
            timeout=60,
        )
    )

# --- training settings (refused at argument checking, before any data) -------------------------
for network in ("convonet", "vgn", "cgn"):
    labels = [] if network == "convonet" else ["{d}/l.npz"]
    for flag, value, expect in (
        ("--steps", "0", r"steps"),
        ("--steps", "-3", r"steps"),
        ("--lr", "1e30", r"lr"),
        ("--lr", "nan", r"lr"),
        ("--lr", "-0.001", r"lr"),
        ("--lr", "0", r"lr"),
        ("--lr", "inf", r"lr"),
    ):
        CASES.append(
            Case(
                name=f"meaning/train-{network}{flag}-{value}",
                row="wrong-result",
                argv=["train", network, *labels, flag, value, "--out", "{d}/net.pt"],
                files={"l.npz": b"not read"},
                expect=expect,
                out="net.pt",
                timeout=30,
            )
        )


# --- Gymnasium keyword arguments ----------------------------------------------------------------
def make_env(**kw):
    def call(d: Path):
        import gymnasium as gym
        import r2s2r  # noqa: F401  (registers the envs)

        args = {**kw, "scenes": str(d / "src")} if kw.get("scenes") == "BAD" else kw
        env = gym.make("R2S2RGrasp", **args)
        env.reset(seed=0)
        return env

    return call


for tag, kw, expect in (
    ("scenes-negative-table-friction", {"scenes": "BAD"}, r"table\.friction: value -1"),
    ("noise-level-nan", {"noise_level": math.nan}, r"noise_level|level"),
    ("noise-level-20", {"noise_level": 20.0}, r"noise_level|level"),
    ("planner-noise-negative", {"planner_noise": -1.0}, r"planner_noise|noise"),
    ("camera-radius-nan", {"camera_radius": math.nan}, r"radius"),
    ("camera-height-inf", {"camera_height": math.inf}, r"height"),
    ("num-cameras-0", {"num_cameras": 0}, r"cameras|rig\.count"),
    ("tsdf-resolution-0", {"tsdf_resolution": 0}, r"resolution"),
    ("points-0", {"points": 0}, r"points"),
):
    setup = scene_with(set_table("friction", -1)) if kw.get("scenes") == "BAD" else None
    CASES.append(
        Case(name=f"meaning/env-{tag}", row="wrong-result", call=make_env(**kw), setup=setup, expect=expect, timeout=60)
    )
