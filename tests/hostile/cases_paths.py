"""Outputs, names and paths: --out folders that hold a user's files or the run's inputs, ids that
climb out of --out, mesh paths that reach foreign files, and numbers the CLI cannot take."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from corpus import REPO, Case, copy_scene, scene_with

SHIPPED = REPO / "scenes" / "default"
SCENE = SHIPPED / "test_0000.json"
URDF = REPO / "scenes" / "grippers" / "panda"


#: Names that must not become file names, and why each is hostile.
BAD_NAMES = {
    "parent": "../../escaped",
    "deep-parent": "../../../../../escaped",
    "absolute": "/tmp/r2s2r-corpus-escaped",
    "separator": "a/escaped",
    "backslash": "a\\escaped",
    "dotdot": "..",
    "dot": ".",
    "hidden": ".escaped",
    "empty": "",
    "long": "x" * 300,
    "nul": "esc\u0000aped",
    "newline": "esc\naped",
    "space": "esc aped",
    "unicode": "escaped\u2215x",
}

#: Verbs that read a scene, with the arguments after the scene's path.
SCENE_VERBS = {
    "info": (["scenes", "info"], [], None),
    "rearrange": (["scenes", "rearrange", "{d}/src"], ["--seed", "1", "--out", "{d}/o/a/b"], "o/a/b"),
    "observe": (["observe"], ["--out", "{d}/obs.npz"], "obs.npz"),
    "label": (["label"], ["--candidates", "5", "--trials", "1", "--out", "{d}/l.npz"], "l.npz"),
    "show": (["scenes", "show"], ["--out", "{d}/s.png"], "s.png"),
}


def _scene_argv(verb: str) -> tuple[list[str], str | None]:
    head, tail, out = SCENE_VERBS[verb]
    if verb == "rearrange":
        return head + tail, out
    return head + ["{d}/src/test_0000.json"] + tail, out


def _set(key: str, value):
    def edit(s):
        s[key] = value

    return edit


def _set_object(index: int, key: str, value):
    def edit(s):
        s["objects"][index][key] = value

    return edit


CASES: list[Case] = []

# --- ids that become file names (security) ------------------------------------------------------
for why, name in BAD_NAMES.items():
    for verb in SCENE_VERBS:
        argv, out = _scene_argv(verb)
        CASES.append(
            Case(
                name=f"paths/scene-id-{why}/{verb}",
                row="security",
                argv=argv,
                setup=scene_with(_set("id", name)),
                expect=r"test_0000\.json.*field id",
                out=out,
            )
        )
    for verb in ("info", "rearrange", "label"):
        argv, out = _scene_argv(verb)
        CASES.append(
            Case(
                name=f"paths/object-id-{why}/{verb}",
                row="security",
                argv=argv,
                setup=scene_with(_set_object(0, "object", name)),
                expect=r"test_0000\.json.*objects\[0\]\.object",
                out=out,
            )
        )
    CASES.append(
        Case(
            name=f"paths/import-id-{why}",
            row="security",
            argv=["objects", "import", str(SHIPPED / "meshes" / "can_0119.ply"), "--category", "can"]
            + ["--id", name, "--out", "{d}/imp"],
            expect=r"id.*(characters|start with|holds)",
            out="imp",
        )
    )

# --- mesh paths that reach outside the scene's folder (security) --------------------------------
FOREIGN = {
    "passwd-relative": "../" * 12 + "etc/passwd",
    "passwd-absolute": "/etc/passwd",
    "climb-back": "meshes/../../outside.ply",
    "proc": "/proc/self/environ",
    "dev-zero": "/dev/zero",
}
for why, target in FOREIGN.items():
    for key in ("mesh", "parts"):
        for verb in ("info", "observe"):
            argv, out = _scene_argv(verb)
            CASES.append(
                Case(
                    name=f"paths/{key}-{why}/{verb}",
                    row="security",
                    argv=argv,
                    setup=scene_with(_set_object(1, key, target)),
                    expect=rf"objects\[1\]\.{key}.*outside the folder(?!.*root:)",
                    out=out,
                )
            )


def _link_out(d: Path) -> None:
    """A link inside the scene's meshes/ folder that points at /etc."""
    copy_scene(d, _set_object(0, "mesh", "meshes/etc/passwd"))
    os.symlink("/etc", d / "src" / "meshes" / "etc")


CASES.append(
    Case(
        name="paths/mesh-through-a-link-out",
        row="security",
        argv=["scenes", "info", "{d}/src/test_0000.json"],
        setup=_link_out,
        expect=r"objects\[0\]\.mesh.*outside the folder(?!.*root:)",
    )
)

# --- --out folders that hold what r2s2r did not write (data loss) -------------------------------
USER_FILES = {
    "a-file": {"keep/important.txt": "precious"},
    "a-hidden-file": {"keep/.config": "precious"},
    "a-subfolder": {"keep/thesis/chapter1.tex": "years of work"},
    "a-json": {"keep/notes.json": "{}"},
    "a-foreign-marker": {"keep/.r2s2r-output": '{"verb": "evaluate"}', "keep/mine.txt": "x"},
    "a-broken-marker": {"keep/.r2s2r-output": "not json", "keep/mine.txt": "x"},
}
for why, files in USER_FILES.items():
    CASES.append(
        Case(
            name=f"paths/generate-out-holds-{why}",
            row="data-loss",
            argv=["scenes", "generate", "--count", "1", "--out", "{d}/keep"],
            files=files,
            expect=r"keep: not replaced",
        )
    )
    CASES.append(
        Case(
            name=f"paths/rearrange-out-holds-{why}",
            row="data-loss",
            argv=["scenes", "rearrange", "{d}/src", "--out", "{d}/keep"],
            files=files,
            setup=lambda d: copy_scene(d),
            expect=r"keep: not replaced",
        )
    )
    CASES.append(
        Case(
            name=f"paths/grippers-import-out-holds-{why}",
            row="data-loss",
            argv=["grippers", "import", str(URDF / "panda_hand.urdf"), "--out", "{d}/keep"],
            files=files,
            expect=r"keep: not replaced",
        )
    )
CASES += [
    Case(
        name="paths/generate-out-is-the-current-folder",
        row="data-loss",
        argv=["scenes", "generate", "--count", "1", "--out", "."],
        files={"important.txt": "precious"},
        expect=r"not replaced.*important\.txt",
    ),
    Case(
        name="paths/generate-out-is-a-file",
        row="data-loss",
        argv=["scenes", "generate", "--count", "1", "--out", "{d}/important.txt"],
        files={"important.txt": "precious"},
        expect=r"important\.txt: not replaced: it exists and is not a folder",
    ),
]
for why, out in {
    "itself": "{d}/src",
    "itself-dot": "{d}/src/.",
    "its-parent": "{d}",
    "itself-slash": "{d}/src/",
}.items():
    CASES.append(
        Case(
            name=f"paths/rearrange-out-is-{why}",
            row="data-loss",
            argv=["scenes", "rearrange", "{d}/src", "--overwrite", "--out", out],
            setup=lambda d: copy_scene(d),
            expect=r"would destroy the input",
        )
    )
CASES.append(
    Case(
        name="paths/grippers-import-out-holds-its-urdf",
        row="data-loss",
        argv=["grippers", "import", "{d}/g/hand.urdf", "--overwrite", "--out", "{d}/g"],
        setup=lambda d: (d / "g").mkdir() or shutil.copy(URDF / "panda_hand.urdf", d / "g" / "hand.urdf"),
        expect=r"would destroy the input",
    )
)

# --- numbers the CLI cannot take (unclear errors before: OverflowError, NaN in JSON) -------------
INT_BAD = {"negative": "-1", "2to64": str(2**64), "huge": str(10**30), "word": "many", "float": "2.5", "empty": ""}
FLOAT_BAD = {"nan": "nan", "inf": "inf", "minus-inf": "-inf", "word": "much", "overflow": "1e999"}
SCENE_ARG = "{repo}/scenes/default/test_0000.json"
CAN = str(SHIPPED / "meshes" / "can_0119.ply")
INT_FLAGS = {
    "generate-count": (["scenes", "generate", "--out", "{d}/o"], "--count"),
    "generate-seed": (["scenes", "generate", "--count", "1", "--out", "{d}/o"], "--seed"),
    "generate-object-seed": (["scenes", "generate", "--count", "1", "--out", "{d}/o"], "--object-seed"),
    "observe-cameras": (["observe", SCENE_ARG, "--out", "{d}/o.npz"], "--cameras"),
    "observe-seed": (["observe", SCENE_ARG, "--out", "{d}/o.npz"], "--seed"),
    "label-candidates": (["label", SCENE_ARG, "--out", "{d}/o.npz"], "--candidates"),
    "label-trials": (["label", SCENE_ARG, "--out", "{d}/o.npz"], "--trials"),
    "label-chunk": (["label", SCENE_ARG, "--out", "{d}/o.npz"], "--chunk"),
    "show-width": (["scenes", "show", SCENE_ARG, "--out", "{d}/o.png"], "--width"),
}
for flag_name, (argv, flag) in INT_FLAGS.items():
    for why, value in INT_BAD.items():
        if why in ("negative", "float") and flag_name.endswith("-seed") and value == "2.5":
            continue
        CASES.append(
            Case(
                name=f"paths/{flag_name}-{why}",
                row="unclear",
                argv=[*argv, flag, value],
                expect=rf"argument {flag}",
            )
        )
FLOAT_FLAGS = {
    "label-threshold": (["label", SCENE_ARG, "--out", "{d}/o.npz"], "--threshold"),
    "label-planner-noise": (["label", SCENE_ARG, "--out", "{d}/o.npz"], "--planner-noise"),
    "observe-radius": (["observe", SCENE_ARG, "--out", "{d}/o.npz"], "--radius"),
    "import-scale": (["objects", "import", str(SHIPPED / "meshes" / "can_0119.ply"), "--out", "{d}/o"], "--scale"),
    "import-friction": (
        ["objects", "import", str(SHIPPED / "meshes" / "can_0119.ply"), "--out", "{d}/o"],
        "--friction",
    ),
    "reconstruct-threshold": (
        ["reconstruct", "{d}/obs.npz", "--scene", SCENE_ARG, "--out", "{d}/r/REPLICA.json"],
        "--threshold",
    ),
}
for flag_name, (argv, flag) in FLOAT_FLAGS.items():
    for why, value in FLOAT_BAD.items():
        CASES.append(
            Case(
                name=f"paths/{flag_name}-{why}",
                row="unclear",
                argv=[*argv, flag, value],
                expect=rf"argument {flag}",
            )
        )
for flag, value in {"--threshold": "1.5", "--planner-noise": "-0.5"}.items():
    CASES.append(
        Case(
            name=f"paths/label{flag}-out-of-range",
            row="unclear",
            argv=["label", SCENE_ARG, "--out", "{d}/o.npz", flag, value],
            expect=rf"argument {flag}|{flag[2:].replace('-', '.?')}",
        )
    )
CASES += [
    Case(
        name="paths/generate-count-beyond-bound",
        row="hang",
        argv=["scenes", "generate", "--count", "1000000000", "--out", "{d}/o"],
        expect=r"argument --count: 1000000000 is out of range",
    ),
    Case(
        name="paths/observe-cameras-beyond-bound",
        row="hang",
        argv=["observe", SCENE_ARG, "--cameras", "100000", "--out", "{d}/o.npz"],
        expect=r"argument --cameras: 100000 is out of range",
    ),
]

# --- a file output that is the run's input (data loss) ------------------------------------------
INPUT_SCENE, INPUT_OBS = "{d}/src/test_0000.json", "{d}/obs.npz"
RECONSTRUCT = ["reconstruct", INPUT_OBS, "--scene", INPUT_SCENE, "--method", "hull"]
FILE_OUTS = {
    "observe-out-is-its-scene": ["observe", INPUT_SCENE, "--out", INPUT_SCENE],
    "label-out-is-its-scene": ["label", INPUT_SCENE, "--candidates", "5", "--out", INPUT_SCENE],
    "reconstruct-out-is-its-scene": [*RECONSTRUCT, "--out", INPUT_SCENE],
    "reconstruct-out-is-its-observation": [*RECONSTRUCT, "--out", INPUT_OBS],
}
for why, argv in FILE_OUTS.items():
    CASES.append(
        Case(
            name=f"paths/{why}",
            row="data-loss",
            argv=argv,
            setup=lambda d: copy_scene(d) or (d / "obs.npz").write_bytes(b"PK"),
            expect=r"would destroy the input",
        )
    )
CASES.append(
    Case(
        name="paths/label-partial-folder-is-a-users",
        row="data-loss",
        argv=["label", SCENE_ARG, "--candidates", "5", "--trials", "1", "--out", "{d}/l.npz"],
        files={"l.npz.partial/thesis.tex": "years of work"},
        expect=r"l\.npz\.partial.*not a partial labelling run",
    )
)
