"""Readers: bad PLY, STL and OBJ meshes, observation npz files, URDF and DAE files, gripper
manifests and scene JSON, given to the verbs that read them. Each refusal must name the file and
the field or value at fault; special files (a FIFO, /dev/zero, a folder) must not block."""

from __future__ import annotations

import io
import json
import os
import random
import shutil
import struct
import zipfile
from pathlib import Path

import numpy as np
from corpus import REPO, Case

SHIPPED = REPO / "scenes" / "default"
SCENE = SHIPPED / "test_0000.json"
GRIPPERS = REPO / "scenes" / "grippers"

CASES: list[Case] = []


def add(name: str, row: str, argv: list[str], expect: str, **kw) -> None:
    CASES.append(Case(name=name, row=row, argv=argv, expect=expect, timeout=kw.pop("timeout", 20), **kw))


def import_argv(file: str) -> list[str]:
    return ["objects", "import", "{d}/" + file, "--category", "can", "--out", "{d}/imp"]


def fifo(name: str):
    return lambda d: os.mkfifo(d / name)


def folder(name: str):
    return lambda d: (d / name).mkdir(parents=True)


def dev_zero(name: str):
    return lambda d: os.symlink("/dev/zero", d / name)


def sparse(name: str, size: int):
    """A file of ``size`` zero bytes that takes no disk space."""

    def make(d: Path) -> None:
        with open(d / name, "wb") as f:
            f.truncate(size)

    return make


#: Special files every reader must refuse without blocking: (what, setup for name, expected words).
SPECIAL = {
    "fifo": (fifo, r"FIFO, not a regular file"),
    "dev-zero": (dev_zero, r"character device, not a regular file"),
    "directory": (folder, r"a directory, not a regular file"),
}

# --- PLY ----------------------------------------------------------------------------------------
XYZ = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
FACE = "element face 1\nproperty list uchar int vertex_indices\n"
TRI = "0 0 0\n0.1 0 0\n0 0.1 0\n"


def ply_ascii(header: str, body: str = "") -> str:
    return f"ply\nformat ascii 1.0\n{header}end_header\n{body}"


def ply_binary(header: str, body: bytes, order: str = "little") -> bytes:
    return f"ply\nformat binary_{order}_endian 1.0\n{header}end_header\n".encode() + body


PLY_TEXT = {
    # name: (file content, expected field and value)
    "element-no-properties-2-pow-64": (
        ply_ascii("element junk 18446744073709551615\n", "0 0 0\n"),
        r"element junk.*count 18446744073709551615",
    ),
    "count-2-pow-64-overflows": (ply_ascii("element vertex 18446744073709551616\n"), r"element vertex.*is not a count"),
    "count-negative": (ply_ascii("element vertex -1\nproperty float x\n"), r"element vertex.*\"-1\" is not a count"),
    "count-not-a-number": (ply_ascii("element vertex many\n"), r"element vertex.*\"many\" is not a count"),
    "count-float": (ply_ascii("element vertex 3.5\n"), r"element vertex.*\"3\.5\" is not a count"),
    "missing-end-header": ("ply\nformat ascii 1.0\n" + XYZ + TRI, r"header.*ends before an end_header"),
    "missing-format": ("ply\n" + XYZ + "end_header\n" + TRI, r"format.*missing format line"),
    "unknown-encoding": (
        "ply\nformat binary_middle_endian 1.0\n" + XYZ + "end_header\n",
        r"format.*unknown encoding \"binary_middle_endian\"",
    ),
    "bad-magic": ("plx\nformat ascii 1.0\nend_header\n", r"magic.*does not start with the line 'ply'"),
    "property-before-element": (ply_ascii("property float x\n" + XYZ), r"header line 3.*property before any element"),
    "unknown-property-type": (
        ply_ascii("element vertex 3\nproperty quad x\n"),
        r"element vertex property x.*unknown type \"quad\"",
    ),
    "unknown-list-type": (
        ply_ascii(XYZ + "element face 1\nproperty list byte int vertex_indices\n"),
        r"property vertex_indices.*unknown list types \"byte\"",
    ),
    "list-length-type-float": (
        ply_ascii(XYZ + "element face 1\nproperty list float int vertex_indices\n", TRI + "3 0 1 2\n"),
        r"property vertex_indices.*list length type float",
    ),
    "face-index-type-float": (
        ply_ascii(XYZ + "element face 1\nproperty list uchar float vertex_indices\n", TRI + "3 0 1 2\n"),
        r"property vertex_indices.*face indices have type float",
    ),
    "face-index-type-double": (
        ply_ascii(XYZ + "element face 1\nproperty list uchar double vertex_index\n", TRI + "3 0 1 2\n"),
        r"property vertex_index.*face indices have type double",
    ),
    "face-with-two-corners": (ply_ascii(XYZ + FACE, TRI + "2 0 1\n"), r"face 0.*has 2 vertices"),
    "vertex-without-z": (
        ply_ascii("element vertex 3\nproperty float x\nproperty float y\n", "0 0\n1 0\n0 1\n"),
        r"element vertex.*needs properties x, y and z",
    ),
    "not-a-number-coordinate": (ply_ascii(XYZ, "0 0 0\n0.1 zero 0\n0 0.1 0\n"), r"vertex 1.*\"zero\" is not a number"),
    "truncated-ascii-vertices": (ply_ascii(XYZ, "0 0 0\n0.1 0 0\n0 0.1\n"), r"vertex 2.*ends early"),
    "truncated-ascii-face": (ply_ascii(XYZ + FACE, TRI + "3 0 1"), r"face 0.*ends early"),
    "face-count-beyond-file": (
        ply_ascii(XYZ + "element face 1000000\nproperty list uchar int vertex_indices\n", TRI + "3 0 1 2\n"),
        r"element face.*count 1000000 needs at least",
    ),
    "long-bad-value-is-cut": (
        ply_ascii(XYZ, "0 0 0\n0.1 0 0\n0 0.1 " + "x" * 100_000 + "\n"),
        r"vertex 2.*\"x{32}\"\.\.\. \(100000 bytes\) is not a number",
    ),
}
for value in ("nan", "NaN", "inf", "-inf", "1e999"):
    PLY_TEXT[f"coordinate-{value}"] = (ply_ascii(XYZ, f"0 0 0\n0.1 {value} 0\n0 0.1 0\n"), r"vertex 1.*non-finite")
for corner, why in {
    "1.5": r"\"1\.5\" is not an integer",
    "2.0": r"\"2\.0\" is not an integer",
    "1e0": r"\"1e0\" is not an integer",
    "7": r"out of range for 3 vertices",
    "-1": r"out of range for 3 vertices",
    "4294967296": r"\"4294967296\" is not an integer in -2147483648\.\.=2147483647",
}.items():
    PLY_TEXT[f"face-index-{corner}"] = (ply_ascii(XYZ + FACE, TRI + f"3 0 1 {corner}\n"), rf"face 0.*{why}")
PLY_TEXT["face-index-uchar-256"] = (
    ply_ascii(XYZ + "element face 1\nproperty list uchar uchar vertex_indices\n", TRI + "3 0 1 256\n"),
    r"face 0.*\"256\" is not an integer in 0\.\.=255",
)
PLY_TEXT["list-length-negative"] = (
    ply_ascii(XYZ + "element face 1\nproperty list char int vertex_indices\n", TRI + "-3 0 1 2\n"),
    r"face 0 vertex_indices.*list length -3",
)
PLY_TEXT["list-length-huge-ascii"] = (
    ply_ascii(XYZ + "element face 1\nproperty list uint int vertex_indices\n", TRI + "4294967295 0 1 2\n"),
    r"face 0 vertex_indices.*list length 4294967295",
)
for count in (2**31, 2**32, 2**63, 2**64 - 1):
    for element in ("vertex", "face"):
        header = XYZ.replace("3", str(count)) if element == "vertex" else XYZ + FACE.replace("1", str(count))
        PLY_TEXT[f"{element}-count-{count}"] = (ply_ascii(header, TRI), rf"element {element}.*count {count}")

BIN_XYZ = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
tri_bin = struct.pack("<9f", 0, 0, 0, 0.1, 0, 0, 0, 0.1, 0)
PLY_BYTES = {
    "binary-list-length-huge": (
        ply_binary(
            BIN_XYZ + "element face 1\nproperty list uint int vertex_indices\n", tri_bin + struct.pack("<I", 2**32 - 1)
        ),
        r"face 0 vertex_indices.*list length 4294967295",
    ),
    "binary-list-length-negative": (
        ply_binary(BIN_XYZ + "element face 1\nproperty list int int vertex_indices\n", tri_bin + struct.pack("<i", -5)),
        r"face 0 vertex_indices.*list length -5",
    ),
    "binary-truncated-vertices": (
        ply_binary(BIN_XYZ, tri_bin[:30]),
        r"element vertex.*count 3 needs at least 36 bytes",
    ),
    "binary-truncated-face": (
        ply_binary(BIN_XYZ + FACE, tri_bin + bytes([3]) + struct.pack("<2i", 0, 1)),
        r"face 0 vertex_indices.*list length 3 does not fit the 8 bytes left",
    ),
    "binary-nan": (
        ply_binary(BIN_XYZ, struct.pack("<9f", 0, 0, 0, float("nan"), 0, 0, 0, 0.1, 0)),
        r"vertex 1.*non-finite",
    ),
    "binary-inf": (
        ply_binary(BIN_XYZ, struct.pack("<9f", 0, 0, 0, 0, 0, 0, 0, float("inf"), 0)),
        r"vertex 2.*non-finite",
    ),
    "binary-big-endian-index-out-of-range": (
        ply_binary(
            BIN_XYZ + FACE,
            struct.pack(">9f", 0, 0, 0, 0.1, 0, 0, 0, 0.1, 0) + bytes([3]) + struct.pack(">3i", 0, 1, 9),
            "big",
        ),
        r"face 0.*out of range for 3 vertices",
    ),
    "binary-negative-index": (
        ply_binary(BIN_XYZ + FACE, tri_bin + bytes([3]) + struct.pack("<3i", 0, 1, -2)),
        r"face 0.*out of range",
    ),
    "header-not-text": (b"ply\nformat ascii 1.0\ncomment \xff\xfe\nend_header\n", r"header.*not text"),
    "header-endless-comment": (
        b"ply\nformat ascii 1.0\ncomment " + b"a" * (1 << 20),
        r"header.*no end_header line in the first 65536 bytes",
    ),
    "single-5-mb-line": (b"p" * (5 << 20), r"header.*no end_header line in the first 65536 bytes"),
    "empty": (b"", r"header.*the file \(0 bytes\) ends before an end_header"),
    "passwd-content": (
        b"root:x:0:0:root:/root:/bin/bash\ndaemon:x:1:1::/:/usr/sbin/nologin\n",
        r"^(?!.*root:x:0).*bad\.ply: header: the file \(66 bytes\) ends before an end_header",
    ),
}


def ply_row(name: str) -> str:
    """Counts hung (or looped forever), float indices were truncated, the rest crashed or misread."""
    return "hang" if "count" in name or "pow" in name else "wrong-result" if "index" in name else "crash"


for name, (content, expect) in {**PLY_TEXT, **PLY_BYTES}.items():
    full = expect if expect.startswith("^") else r"bad\.ply.*" + expect
    add(f"ply/{name}", ply_row(name), import_argv("bad.ply"), full, files={"bad.ply": content}, out="imp")

# --- special files and sizes, for every mesh format ---------------------------------------------
for ext in ("ply", "stl", "obj"):
    for what, (make, words) in SPECIAL.items():
        add(f"{ext}/{what}", "hang", import_argv(f"m.{ext}"), rf"m\.{ext}.*{words}", setup=make(f"m.{ext}"), out="imp")
    add(
        f"{ext}/over-256-mib",
        "crash",
        import_argv(f"big.{ext}"),
        rf"big\.{ext}.*file size 268435457 bytes is over this reader's limit of 268435456 bytes",
        setup=sparse(f"big.{ext}", (256 << 20) + 1),
        out="imp",
    )


# --- meshes that enclose no volume (wrong result: an object of no mass) -------------------------
def flat_tetra(height: float) -> str:
    v = [(0, 0, 0), (0.1, 0, 0), (0, 0.1, 0), (0.03, 0.03, height)]
    f = [(1, 3, 2), (1, 2, 4), (2, 3, 4), (3, 1, 4)]
    return "".join(f"v {x} {y} {z}\n" for x, y, z in v) + "".join(f"f {a} {b} {c}\n" for a, b, c in f)


for height in (1e-6, 1e-9, 1e-12):
    add(
        f"obj/degenerate-volume-{height:g}",
        "wrong-result",
        import_argv("flat.obj"),
        r"flat\.obj: enclosed volume [0-9.e-]+ m³ is degenerate",
        files={"flat.obj": flat_tetra(height)},
        out="imp",
    )


def random_soup(seed: int, shared: bool) -> str:
    rng = random.Random(seed)
    n = 100 if shared else 900
    lines = [f"v {rng.random() * 0.1} {rng.random() * 0.1} {rng.random() * 0.1}" for _ in range(n)]
    for t in range(300):
        corners = [rng.randrange(n) + 1 for _ in range(3)] if shared else [3 * t + 1, 3 * t + 2, 3 * t + 3]
        lines.append("f " + " ".join(map(str, corners)))
    return "\n".join(lines) + "\n"


for seed in (1, 2):
    for shared in (False, True):
        add(
            f"obj/random-300-triangles-{seed}-{'shared' if shared else 'soup'}",
            "wrong-result",
            import_argv("soup.obj"),
            r"soup\.obj.*(degenerate|watertight|positive volume)",
            files={"soup.obj": random_soup(seed, shared)},
            out="imp",
        )
add(
    "obj/two-sided-triangle",
    "wrong-result",
    import_argv("sheet.obj"),
    r"sheet\.obj.*(no positive volume|degenerate)",
    files={"sheet.obj": "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nf 1 2 3\nf 1 3 2\n"},
    out="imp",
)


# --- STL ----------------------------------------------------------------------------------------
def stl_binary(tris: list[tuple[float, ...]], count: int | None = None) -> bytes:
    body = b"".join(struct.pack("<12fH", 0, 0, 1, *t, 0) for t in tris)
    return b"\0" * 80 + struct.pack("<I", len(tris) if count is None else count) + body


ONE = (0, 0, 0, 0.1, 0, 0, 0, 0.1, 0)


def facet(*corners: str) -> str:
    return "facet normal 0 0 1\nouter loop\n" + "".join(f"vertex {c}\n" for c in corners) + "endloop\nendfacet\n"


STL = {
    "count-beyond-file": (stl_binary([ONE], 1000), r"triangle count.*header says 1000 triangles"),
    "count-2-pow-32-minus-1": (stl_binary([ONE], 2**32 - 1), r"triangle count.*4294967295 triangles"),
    "truncated": (stl_binary([ONE, ONE])[:-7], r"triangle count.*header says 2 triangles \(184 bytes\).*177 bytes"),
    "short": (b"\0" * 50, r"header.*50 bytes is too short"),
    "empty": (b"", r"header.*0 bytes is too short"),
    "binary-nan": (stl_binary([(0, 0, 0, float("nan"), 0, 0, 0, 0.1, 0)]), r"triangle 0.*non-finite"),
    "binary-inf": (stl_binary([ONE, (0, 0, 0, 0.1, 0, 0, 0, float("-inf"), 0)]), r"triangle 1.*non-finite"),
    "ascii-nan": ("solid s\n" + facet("0 0 0", "nan 0 0", "0 1 0") + "endsolid s\n", r"line 5.*bad vertex \"nan 0 0\""),
    "ascii-inf": ("solid s\n" + facet("0 0 0", "1 0 0", "0 inf 0") + "endsolid s\n", r"line 6.*bad vertex \"0 inf 0\""),
    "ascii-two-coordinates": (
        "solid s\n" + facet("0 0", "1 0 0", "0 1 0") + "endsolid s\n",
        r"line 4.*bad vertex \"0 0\"",
    ),
    "ascii-four-vertices": (
        "solid s\n" + facet("0 0 0", "1 0 0", "0 1 0", "1 1 0") + "endsolid s\n",
        r"line 7.*a fourth vertex in one facet",
    ),
    "ascii-two-vertices": ("solid s\n" + facet("0 0 0", "1 0 0") + "endsolid s\n", r"line 6.*facet has 2 vertices"),
    "ascii-unknown-keyword": (
        "solid s\nfacet normal 0 0 1\nouter loop\nvortex 0 0 0\n",
        r"line 4.*unexpected keyword \"vortex\"",
    ),
    "ascii-no-facets": ("solid s\nendsolid s\n", r"facets.*no triangles"),
    "ascii-5-mb-line": (
        "solid s\n" + "9" * (5 << 20) + "\n",
        r"line 2.*is 5242880 bytes long, over the limit of 65536",
    ),
}
for name, (content, expect) in STL.items():
    add(f"stl/{name}", "crash", import_argv("bad.stl"), r"bad\.stl.*" + expect, files={"bad.stl": content}, out="imp")

# --- OBJ ----------------------------------------------------------------------------------------
V3 = "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\n"
for corner in ("0", "-4", "4", "1.5", "2.0", "1e0", "99999999999999999999", "-99999999999999999999", "a", "/1", "x/1"):
    add(
        f"obj/face-corner-{corner.replace('/', 'slash')}",
        "wrong-result",
        import_argv("bad.obj"),
        r"bad\.obj: line 4 \(f\): corner \"" + corner.replace(".", r"\.") + r"\" is not a vertex index in 1\.\.=3",
        files={"bad.obj": V3 + f"f 1 2 {corner}\n"},
        out="imp",
    )
OBJ = {
    "two-corners": (V3 + "f 1 2\n", r"line 4 \(f\): has 2 corners"),
    "vertex-two-coordinates": ("v 0 0\n", r"line 1 \(v\): has 2 coordinates"),
    "vertex-nan": ("v 0 nan 0\n", r"line 1 \(v\): bad coordinate \"nan\""),
    "vertex-inf": ("v 0 0 -inf\n", r"line 1 \(v\): bad coordinate \"-inf\""),
    "no-faces": (V3, r"no faces found \(3 vertices\)"),
    "5-mb-line": ("v " + "1" * (5 << 20) + "\n", r"line 1: is 5242882 bytes long, over the limit of 65536"),
    "5-mb-face-line": (V3 + "f" + " 1" * (5 << 19) + "\n", r"line 4: is 5242881 bytes long"),
    "empty": ("", r"no faces found \(0 vertices\)"),
    "binary-garbage": (bytes(range(256)) * 10, r"no faces found"),
}
for name, (content, expect) in OBJ.items():
    add(f"obj/{name}", "crash", import_argv("bad.obj"), r"bad\.obj.*" + expect, files={"bad.obj": content}, out="imp")

# --- observation npz, read by `reconstruct` -----------------------------------------------------
K, H, W = 1, 4, 5


def observation(**replace) -> dict:
    arrays = {
        "format_version": np.int64(1),
        "depth": np.ones((K, H, W), np.float32),
        "masks": np.zeros((K, H, W), np.uint16),
        "intrinsics": np.tile(np.array([[4.0, 0, 2.5], [0, 4.0, 2.0], [0, 0, 1]]), (K, 1, 1)),
        "extrinsics": np.tile(np.eye(4), (K, 1, 1)),
    }
    arrays.update(replace)
    return {k: v for k, v in arrays.items() if v is not None}


def npz(arrays: dict, compressed: bool = False) -> bytes:
    buf = io.BytesIO()
    (np.savez_compressed if compressed else np.savez)(buf, **arrays)
    return buf.getvalue()


def npy_header(descr: str, shape: str, data: bytes = b"") -> bytes:
    header = f"{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}".encode()
    header += b" " * (63 - (10 + len(header)) % 64) + b"\n"
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(header)) + header + data


def zip_of(entries: dict[str, bytes]) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_STORED) as z:
        for name, data in entries.items():
            z.writestr(name, data)
    return buf.getvalue()


def pickled() -> bytes:
    buf = io.BytesIO()
    np.save(buf, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    return zip_of({"format_version.npy": npy_header("<i8", "()", struct.pack("<q", 1)), "depth.npy": buf.getvalue()})


def overlapping() -> bytes:
    one = zip_of({"depth.npy": npy_header("|u1", "(1000,)", b"\7" * 1000)})
    cd = one.index(b"PK\x01\x02")
    end = bytearray(one[-22:])
    record = one[cd:-22]
    end[8:10] = end[10:12] = struct.pack("<H", 3)
    end[12:16] = struct.pack("<I", 3 * len(record))
    return one[:cd] + record * 3 + bytes(end)


NPZ = {
    "not-a-zip": (b"hello, not a zip", r"no zip end record"),
    "empty": (b"", r"no zip end record"),
    "truncated": (npz(observation())[:300], r"no zip end record|truncated"),
    "pickled-array": (pickled(), r"entry \"depth\.npy\": dtype \"\|O\" holds pickled Python objects"),
    "huge-shape": (
        zip_of({"depth.npy": npy_header("<f4", "(1099511627776, 1099511627776, 1)", b"\0" * 16)}),
        r"entry \"depth\.npy\": shape \[1099511627776, 1099511627776, 1\] of <f4 needs more than 2\^64 bytes",
    ),
    "shape-beyond-data": (
        zip_of({"depth.npy": npy_header("<f4", "(1000, 480, 640)", b"\0" * 16)}),
        r"entry \"depth\.npy\": shape \[1000, 480, 640\] of <f4 needs 1228800000 bytes of data, the array has 16",
    ),
    "bad-shape-entry": (zip_of({"depth.npy": npy_header("<f4", "(-1,)")}), r"depth\.npy.*bad npy shape entry \"-1\""),
    "unknown-dtype": (
        zip_of({"depth.npy": npy_header("<q9", "(1,)", b"\0" * 9)}),
        r"depth\.npy.*dtype \"<q9\" is not a numpy",
    ),
    "not-npy-entry": (zip_of({"depth.npy": b"just text"}), r"depth\.npy.*not an npy array \(bad magic\)"),
    "compressed": (npz(observation(), compressed=True), r"compressed \(method 8\)"),
    "depth-float64": (npz(observation(depth=np.ones((K, H, W)))), r"depth: wrong dtype or size"),
    "depth-big-endian": (npz(observation(depth=np.ones((K, H, W), ">f4"))), r"depth: wrong dtype or size"),
    "depth-2d": (npz(observation(depth=np.ones((H, W), np.float32))), r"depth has shape \[4, 5\], not \(K,H,W\)"),
    "masks-wrong-size": (npz(observation(masks=np.zeros((K, H, W + 1), np.uint16))), r"masks: wrong dtype or size"),
    "no-depth": (npz(observation(depth=None)), r"no array 'depth'"),
    "format-version-2": (npz(observation(format_version=np.int64(2))), r"format_version Some\(2\)"),
    "fortran-order": (
        zip_of({"format_version.npy": npy_header("<i8", "()", struct.pack("<q", 1)).replace(b"False", b"True ")}),
        r"Fortran-order arrays are not supported",
    ),
    "overlapping-entries": (
        overlapping(),
        r"entry \"depth\.npy\" makes the entries' sizes add up to more than the file's",
    ),
}
RECONSTRUCT = ["reconstruct", "{d}/obs.npz", "--scene", str(SCENE), "--method", "hull", "--out", "{d}/rep/replica.json"]
for name, (content, expect) in NPZ.items():
    add(f"npz/{name}/reconstruct", "crash", RECONSTRUCT, r"obs\.npz.*" + expect, files={"obs.npz": content}, out="rep")
for what, (make, words) in SPECIAL.items():
    add(f"npz/{what}/reconstruct", "hang", RECONSTRUCT, rf"obs\.npz.*{words}", setup=make("obs.npz"), out="rep")
add(
    "npz/over-1-gib/reconstruct",
    "crash",
    RECONSTRUCT,
    r"obs\.npz.*file size 1073741825 bytes is over",
    setup=sparse("obs.npz", (1 << 30) + 1),
    out="rep",
)


def load_observation(d: Path):
    from r2s2r import sensing

    return sensing.load(d / "obs.npz")


for name in ("not-a-zip", "pickled-array", "huge-shape", "overlapping-entries"):
    content, expect = NPZ[name]
    CASES.append(
        Case(
            name=f"npz/{name}/sensing.load",
            row="crash",
            call=load_observation,
            expect=r"obs\.npz.*" + expect,
            files={"obs.npz": content},
        )
    )
# An npz where a scene is read (observe and label take a scene, not an observation).
for verb, tail, out in (
    ("observe", ["--out", "{d}/o.npz"], "o.npz"),
    ("label", ["--candidates", "5", "--trials", "1", "--out", "{d}/l.npz"], "l.npz"),
    ("scenes", None, None),
):
    argv = ["scenes", "info", "{d}/obs.npz"] if tail is None else [verb, "{d}/obs.npz", *tail]
    add(
        f"npz/given-as-scene/{verb}",
        "unclear",
        argv,
        r"obs\.npz.*\(json\)",
        files={"obs.npz": npz(observation())},
        out=out,
    )

# --- URDF and DAE, read by `grippers import` and by `label --gripper` ---------------------------
PANDA = GRIPPERS / "panda"
DEEP = 200_000


def urdf_with_mesh(filename: str) -> str:
    text = (PANDA / "panda_hand.urdf").read_text()
    return text.replace('filename="meshes/finger.obj"', f'filename="{filename}"', 1)


def panda_copy(d: Path) -> Path:
    g = d / "g"
    shutil.copytree(PANDA, g)
    return g


def panda_with(edit):
    """A copy of the shipped panda in ``d/g`` with ``edit(folder)`` applied; label reads it."""
    return lambda d: edit(panda_copy(d))


LAUGHS = (
    '<?xml version="1.0"?>\n<!DOCTYPE lolz [<!ENTITY lol "lol">'
    + "".join(f'<!ENTITY lol{i} "{("&lol" + (str(i - 1) if i > 1 else "") + ";") * 10}">' for i in range(1, 10))
    + ']>\n<robot name="&lol9;"><link name="a"/></robot>\n'
)
URDF = {
    "nested-200000": (
        f'<robot name="r">{"<a>" * DEEP}{"</a>" * DEEP}</robot>',
        r"element <a> at byte \d+: depth 65: elements nest deeper than 64",
    ),
    "entity-expansion": (LAUGHS, r"parse error"),
    "not-xml": ("this is not XML at all {", r"parse error"),
    "binary": (bytes(range(256)), r"byte \d+ is not UTF-8 text"),
    "empty": ("", r"parse error"),
    "unclosed": ('<robot name="r"><link name="a">', r"parse error"),
    "mesh-missing": (urdf_with_mesh("meshes/nowhere.obj"), r"nowhere\.obj does not exist"),
    "mesh-foreign": (urdf_with_mesh("/etc/passwd"), r"^(?!.*root:x:0).*passwd.*unknown mesh file extension"),
    "mesh-scheme": (urdf_with_mesh("http://example.com/finger.obj"), r"URI scheme http:// is not supported"),
}
for name, (content, expect) in URDF.items():
    argv = ["grippers", "import", "{d}/bad.urdf", "--out", "{d}/g"]
    full = expect if expect.startswith("^") else r"bad\.urdf.*" + expect
    add(f"urdf/{name}", "crash", argv, full, files={"bad.urdf": content}, out="g", timeout=30)
for what, (make, words) in SPECIAL.items():
    add(
        f"urdf/{what}",
        "hang",
        ["grippers", "import", "{d}/bad.urdf", "--out", "{d}/g"],
        rf"bad\.urdf.*{words}",
        setup=make("bad.urdf"),
        out="g",
    )
add(
    "urdf/over-32-mib",
    "crash",
    ["grippers", "import", "{d}/bad.urdf", "--out", "{d}/g"],
    r"bad\.urdf.*file size 33554433 bytes is over",
    setup=sparse("bad.urdf", (32 << 20) + 1),
    out="g",
)

# A finger mesh that is hostile: the URDF is the shipped one, its mesh is replaced.
MESHES = {
    "ply-huge-count": (
        "finger.ply",
        ply_ascii("element junk 18446744073709551615\n"),
        r"element junk.*count 18446744073709551615",
    ),
    "obj-float-index": ("finger.obj", V3 + "f 1 2 2.5\n", r"line 4 \(f\): corner \"2\.5\""),
    "stl-count-beyond-file": ("finger.stl", stl_binary([ONE], 99), r"triangle count.*99 triangles"),
    "dae-nested-200000": (
        "finger.dae",
        f"<COLLADA>{'<node>' * DEEP}{'</node>' * DEEP}</COLLADA>",
        r"element <node> at byte \d+: depth 129: elements nest deeper than 128",
    ),
    "dae-not-xml": ("finger.dae", "not xml <", r"finger\.dae: XML error at byte"),
    "dae-entity-expansion": ("finger.dae", LAUGHS.replace("robot", "COLLADA"), r"finger\.dae"),
}


def with_mesh(name: str, content: str | bytes):
    def edit(g: Path) -> None:
        (g / "meshes" / name).write_bytes(content.encode() if isinstance(content, str) else content)
        urdf = g / "panda_hand.urdf"
        urdf.write_text(urdf.read_text().replace("meshes/finger.obj", f"meshes/{name}"))

    return edit


def with_special_mesh(name: str, make):
    def edit(g: Path) -> None:
        make(name)(g / "meshes")
        urdf = g / "panda_hand.urdf"
        urdf.write_text(urdf.read_text().replace("meshes/finger.obj", f"meshes/{name}"))

    return edit


LABEL = ["label", str(SCENE), "--gripper", "{d}/g", "--candidates", "5", "--trials", "1", "--out", "{d}/l.npz"]
for name, (file, content, expect) in MESHES.items():
    add(
        f"urdf/finger-{name}/grippers-import",
        "crash",
        ["grippers", "import", "{d}/g/panda_hand.urdf", "--out", "{d}/out"],
        rf"meshes/{file}.*" + expect,
        setup=panda_with(with_mesh(file, content)),
        out="out",
        timeout=30,
    )
    add(
        f"urdf/finger-{name}/label",
        "crash",
        LABEL,
        rf"meshes/{file}.*" + expect,
        setup=panda_with(with_mesh(file, content)),
        out="l.npz",
        timeout=30,
    )
for what, (make, words) in SPECIAL.items():
    add(
        f"urdf/finger-{what}/label",
        "hang",
        LABEL,
        rf"meshes/finger\.stl.*{words}",
        setup=panda_with(with_special_mesh("finger.stl", make)),
        out="l.npz",
    )
    add(
        f"manifest/{what}/label",
        "hang",
        LABEL,
        rf"manifest\.json.*{words}",
        setup=panda_with(lambda g, make=make: ((g / "manifest.json").unlink(), make("manifest.json")(g))),
        out="l.npz",
    )
add(
    "manifest/over-1-mib/label",
    "crash",
    LABEL,
    r"manifest\.json.*file size 1048577 bytes is over",
    setup=panda_with(lambda g: os.truncate(g / "manifest.json", (1 << 20) + 1)),
    out="l.npz",
)
add(
    "manifest/not-json/label",
    "crash",
    LABEL,
    r"manifest\.json: manifest:",
    setup=panda_with(lambda g: (g / "manifest.json").write_text("{not json")),
    out="l.npz",
)
add(
    "urdf/nested-200000/label",
    "crash",
    LABEL,
    r"panda_hand\.urdf.*nest deeper than 64",
    setup=panda_with(lambda g: (g / "panda_hand.urdf").write_text(URDF["nested-200000"][0])),
    out="l.npz",
)

# --- scene JSON, read by `scenes info` (and observe, label) -------------------------------------
SCENES = {
    "not-json": ("{this is not json", r"\(json\)"),
    "empty": ("", r"\(json\).*EOF"),
    "binary": (bytes(range(256)), r"\(json\)"),
    "nested-arrays-100000": ("[" * 100_000 + "]" * 100_000, r"\(json\).*recursion limit"),
    "nested-objects-100000": ('{"a":' * 100_000 + "1" + "}" * 100_000, r"\(json\).*recursion limit"),
    "nested-in-a-field": (
        '{"format": "r2s2r-scene", "version": 1, "table": ' + "[" * 5000 + "]" * 5000 + "}",
        r"\(json\).*recursion limit",
    ),
    "5-mb-string": (
        '{"format": "' + "x" * (5 << 20) + '"}',
        r"format.*expected \"r2s2r-scene\", found \"x{32}\"\.\.\. \(5242880 bytes\)",
    ),
}
for name, (content, expect) in SCENES.items():
    add(f"scene/{name}", "crash", ["scenes", "info", "{d}/s.json"], r"s\.json.*" + expect, files={"s.json": content})
for what, (make, words) in SPECIAL.items():
    add(f"scene/{what}", "hang", ["scenes", "info", "{d}/s.json"], rf"s\.json.*{words}", setup=make("s.json"))
add(
    "scene/100-mb",
    "crash",
    ["scenes", "info", "{d}/s.json"],
    r"s\.json.*file size 104857600 bytes is over this reader's limit of 16777216 bytes",
    setup=sparse("s.json", 100 << 20),
)


def scene_with_mesh(content: bytes | str | None, make=None):
    """The shipped test_0000 in ``d/src`` with its first object's mesh replaced."""

    def setup(d: Path) -> None:
        src = d / "src"
        (src / "meshes").mkdir(parents=True)
        scene = json.loads(SCENE.read_text())
        for o in scene["objects"]:
            for key in ("mesh", "parts"):
                shutil.copy(SHIPPED / o[key], src / o[key])
        first = src / scene["objects"][0]["mesh"]
        first.unlink()
        if make:
            make(first.name)(first.parent)
        else:
            first.write_bytes(content.encode() if isinstance(content, str) else content)
        (src / "test_0000.json").write_text(json.dumps(scene))

    return setup


SCENE_VERBS = {
    "info": (["scenes", "info", "{d}/src/test_0000.json"], None),
    "observe": (["observe", "{d}/src/test_0000.json", "--out", "{d}/o.npz"], "o.npz"),
}
SCENE_MESHES = {
    "huge-count": (ply_ascii("element junk 18446744073709551615\n"), r"element junk.*count 18446744073709551615"),
    "float-index": (ply_ascii(XYZ + FACE, TRI + "3 0 1 1.5\n"), r"face 0.*\"1\.5\" is not an integer"),
    "endless-header": ("ply\ncomment " + "a" * (1 << 20), r"header: no end_header line in the first 65536 bytes"),
}
for verb, (argv, out) in SCENE_VERBS.items():
    for name, (content, expect) in SCENE_MESHES.items():
        add(
            f"scene/mesh-{name}/{verb}",
            "crash",
            argv,
            r"test_0000\.json: field objects\[0\]\.mesh: .*mug_0143\.ply: " + expect,
            setup=scene_with_mesh(content),
            out=out,
        )
    add(
        f"scene/mesh-fifo/{verb}",
        "hang",
        argv,
        r"field objects\[0\]\.mesh: .*mug_0143\.ply: is a FIFO, not a regular file",
        setup=scene_with_mesh(None, fifo),
        out=out,
    )
