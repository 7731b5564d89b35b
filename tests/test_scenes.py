"""`r2s2r scenes` and `r2s2r.scenes`: determinism, counts, rearrangement and error messages."""

from __future__ import annotations

import filecmp
import glob
import json
import os

import pytest
import r2s2r as rr
from conftest import r2s2r


def tree_equal(a: str, b: str) -> bool:
    cmp = filecmp.dircmp(a, b)
    if cmp.left_only or cmp.right_only or cmp.diff_files or cmp.funny_files:
        return False
    _, mismatch, errors = filecmp.cmpfiles(a, b, cmp.common_files, shallow=False)
    return (
        not mismatch and not errors and all(tree_equal(os.path.join(a, d), os.path.join(b, d)) for d in cmp.common_dirs)
    )


def test_same_seed_same_bytes_other_seed_differs(tmp_path):
    for name, seed in [("a", "7"), ("b", "7"), ("c", "8")]:
        r2s2r("scenes", "generate", "--split", "test", "--count", "2", "--seed", seed, "--out", str(tmp_path / name))
    assert tree_equal(str(tmp_path / "a"), str(tmp_path / "b"))
    assert not tree_equal(str(tmp_path / "a"), str(tmp_path / "c"))


def test_scenes_hold_5_to_10_objects_of_the_split(scene_dir):
    files = sorted(glob.glob(os.path.join(scene_dir, "*.json")))
    assert [os.path.basename(f) for f in files] == ["test_0000.json", "test_0001.json"]
    for f in files:
        d = json.load(open(f))
        assert d["format"] == "r2s2r-scene" and d["version"] == 1
        assert 5 <= len(d["objects"]) <= 10
        for o in d["objects"]:
            assert os.path.exists(os.path.join(scene_dir, o["mesh"]))
            assert o["pose"]["position"][2] > -0.003


def test_info_lists_every_object(scene_dir):
    out = r2s2r("scenes", "info", os.path.join(scene_dir, "test_0000.json")).stdout
    n = len(json.load(open(os.path.join(scene_dir, "test_0000.json")))["objects"])
    assert out.count("convex parts") == n


def test_rearrange_keeps_objects_and_moves_them(scene_dir, tmp_path):
    out = tmp_path / "rearranged"
    r2s2r("scenes", "rearrange", scene_dir, "--seed", "1", "--out", str(out))
    a = rr.scenes.describe(os.path.join(scene_dir, "test_0000.json"))
    b = rr.scenes.describe(str(out / "test_0000_rearranged.json"))
    assert [o["object"] for o in a["objects"]] == [o["object"] for o in b["objects"]]
    assert b["source"] == {"kind": "rearranged", "scene": "test_0000"}
    moved = sum(o["position"] != p["position"] for o, p in zip(a["objects"], b["objects"]))
    assert moved == len(a["objects"])


def test_malformed_scene_names_file_and_field(scene_dir, tmp_path):
    d = json.load(open(os.path.join(scene_dir, "test_0000.json")))
    d["objects"][1]["friction"] = -2
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(d))
    p = r2s2r("scenes", "info", str(bad), check=False)
    assert p.returncode == 2
    assert "bad.json" in p.stderr and "objects[1].friction" in p.stderr and "-2" in p.stderr
    assert "Traceback" not in p.stderr
    with pytest.raises(rr.R2S2RError, match=r"objects\[1\]\.friction"):
        rr.scenes.describe(bad)


def test_missing_scene_file_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.json"):
        rr.scenes.describe(tmp_path / "nope.json")


def test_bad_split_and_count_are_value_errors(tmp_path):
    with pytest.raises(ValueError, match="split"):
        rr.scenes.generate("validation", 1, 0, tmp_path / "x")
    with pytest.raises(ValueError, match="count"):
        rr.scenes.generate("test", 0, 0, tmp_path / "x")
    assert not (tmp_path / "x").exists()


def test_unplaceable_objects_fail_without_leaving_output(tmp_path):
    out = tmp_path / "crowded"
    p = r2s2r(
        "scenes",
        "generate",
        "--count",
        "1",
        "--min-objects",
        "60",
        "--max-objects",
        "60",
        "--out",
        str(out),
        check=False,
    )
    assert p.returncode == 2, p.stderr
    assert "min_objects" in p.stderr or "could not be placed" in p.stderr
    assert not out.exists() and os.listdir(tmp_path) == []
