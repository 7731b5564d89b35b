"""The hostile-input corpus (tests/hostile/): every bad input gets one clear error and changes
nothing on disk; and the harness itself catches each way a refusal can fall short."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from collections import Counter
from pathlib import Path

HOSTILE = Path(__file__).parent / "hostile"
CORPUS = HOSTILE / "corpus.py"
#: The issue's table rows; each must have cases.
ROWS = ("security", "data-loss", "crash", "hang", "panic", "wrong-result", "unclear")


def _run(tmp_path, *args):
    report = tmp_path / "records.json"
    p = subprocess.run(
        [sys.executable, str(CORPUS), "--json", str(report), *args], capture_output=True, text=True, timeout=1500
    )
    return p, json.loads(report.read_text())


def test_every_bad_input_is_refused_cleanly(tmp_path):
    p, records = _run(tmp_path)
    bad = [f"{r['name']}: {r['why']}" for r in records if not r["ok"]]
    assert not bad, f"{len(bad)} of {len(records)} refusals fell short:\n" + "\n".join(bad[:40])
    assert len(records) >= 300, f"the corpus holds {len(records)} cases, fewer than 300"
    rows = Counter(r["row"] for r in records)
    assert all(rows[r] for r in ROWS), f"rows without cases: {[r for r in ROWS if not rows[r]]}"
    print(p.stdout.strip().splitlines()[-1])


HARNESS_CASES = """
import os, time, sys
from pathlib import Path
from corpus import Case, REPO

def abort(d):
    os.abort()

def sleep(d):
    time.sleep(60)

def untyped(d):
    raise RuntimeError("boom")

CASES = [
    Case(name="accepted", row="unclear", argv=["scenes", "info", str(REPO / "scenes/default/test_0000.json")],
         expect="."),
    Case(name="crash", row="crash", call=abort, expect="."),
    Case(name="hang", row="hang", call=sleep, expect=".", timeout=3),
    Case(name="untyped", row="unclear", call=untyped, expect="."),
    Case(name="wrong-message", row="unclear", argv=["scenes", "generate", "--count", "-1", "--out", "{d}/o"],
         expect="no such words"),
    Case(name="writes-beside", row="data-loss", call=lambda d: (d / "stray.txt").write_text("x") and int("x"),
         expect="."),
    Case(name="writes-above", row="security", call=lambda d: (d.parent.parent / "up.txt").write_text("x")
         and int("x"), expect="."),
    Case(name="deletes", row="data-loss", files={"keep.txt": "x"},
         call=lambda d: (d / "keep.txt").unlink() or int("x"), expect="."),
    Case(name="clean", row="unclear", argv=["scenes", "generate", "--count", "-1", "--out", "{d}/o"],
         expect="argument --count"),
]
"""


def test_the_harness_catches_each_shortfall(tmp_path):
    cases = tmp_path / "harness_cases.py"
    cases.write_text(textwrap.dedent(HARNESS_CASES))
    _, records = _run(tmp_path, "--only", str(cases))
    why = {r["name"]: r["why"] or "" for r in records}
    assert why["accepted"].startswith("exit 0"), why
    assert why["crash"].startswith("crash"), why
    assert why["hang"].startswith("hang"), why
    assert why["untyped"].startswith("untyped RuntimeError"), why
    assert why["wrong-message"].startswith("message does not match"), why
    for name in ("writes-beside", "writes-above", "deletes"):
        assert why[name].startswith("files changed"), (name, why)
    assert why["clean"] == "", why
