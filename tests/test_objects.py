"""`r2s2r objects`: the recipe file, and importing third-party meshes in other units and frames."""

from __future__ import annotations

import json
import math
import struct

import pytest
import r2s2r as rr
from conftest import r2s2r


def test_generate_writes_546_recipes(tmp_path):
    out = tmp_path / "objects.json"
    r2s2r("objects", "generate", "--seed", "0", "--out", str(out))
    d = json.load(open(out))
    assert d["format"] == "r2s2r-object-set"
    assert len(d["set"]["recipes"]) == 546
    assert set(d["set"]["splits"]) == {"train", "test"}


def write_binary_stl(path, triangles):
    with open(path, "wb") as f:
        f.write(b"solid but actually binary".ljust(80, b" "))
        f.write(struct.pack("<I", len(triangles)))
        for tri in triangles:
            f.write(struct.pack("<3f", 0, 0, 0))
            for v in tri:
                f.write(struct.pack("<3f", *v))
            f.write(b"\0\0")


def y_up_cylinder_cm(radius=4.0, height=12.0, n=48):
    """A closed cylinder in centimetres with y up, as triangle soup, with one small hole."""
    tris = []
    for j in range(n):
        a0, a1 = 2 * math.pi * j / n, 2 * math.pi * (j + 1) / n
        p0 = (radius * math.cos(a0), radius * math.sin(a0))
        p1 = (radius * math.cos(a1), radius * math.sin(a1))
        b0, b1 = (p0[0], 0.0, -p0[1]), (p1[0], 0.0, -p1[1])
        t0, t1 = (p0[0], height, -p0[1]), (p1[0], height, -p1[1])
        tris += [(b0, t1, b1), (b0, t0, t1)]
        tris.append(((0.0, 0.0, 0.0), b1, b0))
        if j != 5:  # a missing cap triangle: a small hole to fill
            tris.append(((0.0, height, 0.0), t0, t1))
    return tris


def test_import_y_up_centimetre_stl_comes_out_upright_in_metres(tmp_path):
    src = tmp_path / "scan.stl"
    write_binary_stl(src, y_up_cylinder_cm())
    out = tmp_path / "objects"
    r2s2r("objects", "import", str(src), "--category", "can", "--scale", "0.01", "--up", "y", "--out", str(out))
    rep = json.load(open(out / "scan.json"))
    assert rep["format"] == "r2s2r-object" and rep["category"] == "can"
    r = rr.objects.import_mesh(src, "can", tmp_path / "again", scale=0.01, up="y", cache_dir=None)
    x, y, z = r["extent_m"]
    assert abs(z - 0.12) < 1e-4 and abs(x - 0.08) < 1e-3 and abs(y - 0.08) < 1e-3
    assert abs(r["volume_m3"] - math.pi * 0.04**2 * 0.12) / (math.pi * 0.04**2 * 0.12) < 0.01


def test_import_errors_name_the_file(tmp_path):
    bad = tmp_path / "garbage.obj"
    bad.write_text("v 0 0 zero\n")
    p = r2s2r("objects", "import", str(bad), "--category", "can", "--out", str(tmp_path / "o"), check=False)
    assert p.returncode == 2 and "garbage.obj" in p.stderr and "Traceback" not in p.stderr
    with pytest.raises(ValueError, match="category"):
        rr.objects.import_mesh(bad, "teapot", tmp_path / "o")
    with pytest.raises(FileNotFoundError):
        rr.objects.import_mesh(tmp_path / "missing.stl", "can", tmp_path / "o")
