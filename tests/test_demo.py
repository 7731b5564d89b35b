"""`r2s2r demo` and the shipped default scenes."""

from __future__ import annotations

import filecmp
import os

from conftest import r2s2r

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_demo_runs_the_whole_loop_and_writes_report_and_pictures(tmp_path):
    # The loop's wiring at a tiny size; `make demo` runs the defaults (checked by shared/checks/demo).
    out = tmp_path / "demo"
    p = r2s2r("demo", "--candidates", "60", "--trials", "2", "--cgn-steps", "3", "--vgn-steps", "2", "--out", str(out))
    report = (out / "report.md").read_text()
    assert "# r2s2r demo" in report and "replica.png" in report
    for policy in ("CGN", "VGN", "replica labels"):
        assert f"| {policy}" in report, policy
        assert policy in p.stdout
    for f in ["replica.png", "grasps_cgn.png", "grasps_vgn.png"]:
        assert (out / f).read_bytes()[:4] == b"\x89PNG"


def test_shipped_default_scenes_are_what_the_generator_makes(tmp_path):
    """scenes/default is `scenes generate --split test --count 5 --seed 0`; regenerate it when this fails."""
    out = tmp_path / "default"
    r2s2r("scenes", "generate", "--split", "test", "--count", "5", "--seed", "0", "--out", str(out))
    shipped = os.path.join(ROOT, "scenes", "default")
    cmp = filecmp.dircmp(shipped, out)
    assert not cmp.left_only and not cmp.right_only
    _, mismatch, errors = filecmp.cmpfiles(shipped, out, cmp.common_files, shallow=False)
    assert not mismatch and not errors, mismatch
