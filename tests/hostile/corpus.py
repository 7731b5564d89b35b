"""The hostile-input corpus: bad files and arguments, each with the error it must get.

Every case is one bad input to the ``r2s2r`` CLI (``argv``) or to the Python API (``call``). A case
passes when it is refused the way a user can act on: exit code 2 (CLI) or a typed exception
(API), no traceback, panic or "internal error" in the output, a message that matches ``expect``
(the file, the field, the value), and nothing changed on disk: no output, no half-written or
temporary file, nothing outside ``--out``.

The cases live in ``cases_*.py`` beside this file, each defining ``CASES``. Cases run in worker
processes that a case can crash or hang without taking the run down: a worker that dies is a
``crash``, one silent past the case's ``timeout`` is a ``hang``, and both are restarted.

    python tests/hostile/corpus.py                 # every case, a line per failure, a summary
    python tests/hostile/corpus.py --only readers  # the cases of cases_readers.py
    python tests/hostile/corpus.py -k 'ply/'       # the cases whose name matches a regex
    python tests/hostile/corpus.py --list          # names and rows, nothing run
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import hashlib
import importlib
import importlib.util
import io
import json
import os
import re
import select
import shutil
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path
from typing import Callable

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
#: The issue's table rows a case can belong to.
ROWS = ("security", "data-loss", "crash", "hang", "panic", "wrong-result", "unclear", "leftovers")
#: Words that mean the user saw a crash instead of an error.
UNCLEAR = re.compile(r"Traceback|panicked|internal error|RUST_BACKTRACE")
#: Exceptions that count as typed errors from the Python API (R2S2RError is added on import).
TYPED = (ValueError, TypeError, FileNotFoundError, PermissionError, IsADirectoryError, KeyError)
#: A worker may use this much address space: a reader that ignores its bounds fails fast here
#: instead of taking the machine (the issue's /dev/zero case reached 23.5 GB).
WORKER_MEMORY = 6 << 30


@dataclasses.dataclass
class Case:
    """One bad input and what its refusal must look like."""

    #: Unique name, ``area/what``.
    name: str
    #: The issue table's row: one of ``ROWS``.
    row: str
    #: Regex (re.S) the error output or exception message must match.
    expect: str
    #: CLI arguments after ``r2s2r``; ``{d}`` is the case's folder, ``{repo}`` the checkout.
    argv: list[str] | None = None
    #: Python-API case: called with the case's folder, must raise a typed exception.
    call: Callable[[Path], object] | None = None
    #: Files written under ``{d}`` before the run: relative path to bytes or text.
    files: dict[str, bytes | str] = dataclasses.field(default_factory=dict)
    #: Builds further inputs under the case's folder before the run.
    setup: Callable[[Path], None] | None = None
    #: The output path (relative to ``{d}``) that must not exist after the refusal.
    out: str | None = None
    #: Seconds before the case counts as a hang.
    timeout: float = 30.0

    def __post_init__(self):
        if self.row not in ROWS:
            raise ValueError(f"case {self.name}: row {self.row!r} is not one of {ROWS}")
        if (self.argv is None) == (self.call is None):
            raise ValueError(f"case {self.name}: give exactly one of argv and call")


# --- helpers for the case files -------------------------------------------------------------------

#: The shipped default scenes, which cases copy and spoil.
SHIPPED = REPO / "scenes" / "default"


def copy_scene(d: Path, edit=None, name: str = "src") -> Path:
    """The shipped test_0000 and the meshes it names in ``d/name``, with ``edit(scene_dict)`` applied."""
    src = d / name
    (src / "meshes").mkdir(parents=True, exist_ok=True)
    scene = json.loads((SHIPPED / "test_0000.json").read_text())
    for o in scene["objects"]:
        for key in ("mesh", "parts"):
            shutil.copy(SHIPPED / o[key], src / o[key])
    if edit:
        edit(scene)
    (src / "test_0000.json").write_text(json.dumps(scene))
    return src / "test_0000.json"


def scene_with(edit):
    """A case's ``setup`` that copies the shipped scene with ``edit`` applied."""
    return lambda d: copy_scene(d, edit)


def load_cases(only: str | None = None, pattern: str | None = None) -> list[Case]:
    """Every case of ``cases_*.py`` (or of ``cases_ONLY.py``), optionally filtered by name.

    ``only`` may also be the path of a file of cases elsewhere (the harness's own tests use it).
    """
    sys.path.insert(0, str(HERE))
    cases: list[Case] = []
    if only and only.endswith(".py"):
        spec = importlib.util.spec_from_file_location("extra_cases", only)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        paths, cases = [], list(module.CASES)
    else:
        paths = sorted(HERE.glob("cases_*.py"))
    for path in paths:
        if only and path.stem != f"cases_{only}":
            continue
        cases.extend(importlib.import_module(path.stem).CASES)
    names = Counter(c.name for c in cases)
    twice = [n for n, k in names.items() if k > 1]
    if twice:
        raise ValueError(f"case names used twice: {twice[:5]}")
    if pattern:
        cases = [c for c in cases if re.search(pattern, c.name)]
    return cases


def _fill(case: Case, d: Path) -> list[str] | None:
    for rel, data in case.files.items():
        p = d / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data.encode() if isinstance(data, str) else data)
    if case.setup:
        case.setup(d)
    if case.argv is None:
        return None
    return [a.replace("{d}", str(d)).replace("{repo}", str(REPO)) for a in case.argv]


def snapshot(root: Path) -> dict[str, str]:
    """Path to a fingerprint of every entry under ``root`` (content hash for small files)."""
    seen: dict[str, str] = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in dirnames + filenames:
            p = Path(dirpath, name)
            try:
                st = p.lstat()
            except OSError:
                continue
            if p.is_dir() and not p.is_symlink():
                seen[str(p.relative_to(root))] = "dir"  # a look inside changes a folder's times
                continue
            mark = f"{st.st_mode:o}:{st.st_size}:{st.st_mtime_ns}"
            if p.is_file() and not p.is_symlink() and st.st_size < (1 << 20):
                mark += ":" + hashlib.sha256(p.read_bytes()).hexdigest()[:16]
            seen[str(p.relative_to(root))] = mark
    return seen


# --- the worker: runs cases in-process, one JSON line per case on its result pipe ---------------


def _run_one(case: Case, d: Path, argv: list[str] | None, log: Path) -> dict:
    from r2s2r import R2S2RError

    buf = io.StringIO()
    # Output from Rust and from child processes goes to the file descriptors, not sys.stderr.
    with open(log, "w+") as f:
        saved = os.dup(1), os.dup(2)
        os.dup2(f.fileno(), 1)
        os.dup2(f.fileno(), 2)
        old = os.getcwd()
        try:
            os.chdir(d)
            with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(buf):
                if argv is not None:
                    from r2s2r.cli import main

                    try:
                        rc = main(argv)
                    except SystemExit as e:  # argparse's own refusals
                        rc = e.code if isinstance(e.code, int) else 2
                    except BaseException as e:  # noqa: BLE001 - an escaped exception is the failure shown
                        import traceback

                        traceback.print_exc()
                        rc = f"raised {type(e).__name__}"
                    result = {"rc": rc}
                else:
                    try:
                        case.call(d)
                        result = {"rc": "returned"}
                    except (R2S2RError, *TYPED) as e:
                        result = {"rc": "typed", "exc": type(e).__name__, "msg": str(e)}
                    except BaseException as e:  # noqa: BLE001 - an untyped exception is the failure shown
                        result = {"rc": f"untyped {type(e).__name__}", "msg": str(e)}
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os.chdir(old)
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
        f.seek(0)
        result["output"] = (buf.getvalue() + f.read())[-4000:]
    return result


def worker(result_fd: int) -> None:
    """Reads ``INDEX ROOT`` lines from stdin and writes one JSON result line per case.

    The case's folder is ``ROOT/a/b/case``; its arguments and output log lie beside ``ROOT``, so
    that a write up to three levels above the case's folder shows in ``ROOT``'s snapshot.
    """
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (WORKER_MEMORY, WORKER_MEMORY))
    cases = load_cases(os.environ.get("CORPUS_ONLY") or None, os.environ.get("CORPUS_K") or None)
    out = os.fdopen(result_fd, "w", buffering=1)
    for line in sys.stdin:
        index, root = line.split(maxsplit=1)
        case = cases[int(index)]
        root = Path(root.strip())
        d = root / "a" / "b" / "case"
        argv = json.loads(root.with_suffix(".argv").read_text())
        result = _run_one(case, d, argv, root.with_suffix(".log"))
        out.write(json.dumps({"index": int(index), **result}) + "\n")


# --- the parent: prepares each case, hands it to a worker, judges the result -------------------


class _Worker:
    def __init__(self, env: dict[str, str]):
        r, w = os.pipe()
        self.proc = subprocess.Popen(
            [sys.executable, __file__, "--worker", str(w)],
            stdin=subprocess.PIPE,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            pass_fds=(w,),
            env=env,
            text=True,
        )
        os.close(w)
        self.results = os.fdopen(r, "r")
        self.case: int | None = None
        self.started = 0.0

    def give(self, index: int, root: Path) -> None:
        self.case, self.started = index, time.monotonic()
        self.proc.stdin.write(f"{index} {root}\n")
        self.proc.stdin.flush()

    def kill(self) -> None:
        self.proc.kill()
        self.proc.wait()
        self.results.close()


def judge(case: Case, result: dict, before: dict[str, str], after: dict[str, str]) -> str | None:
    """Why the case's refusal falls short, or None when it is as it must be."""
    rc, output = result["rc"], result.get("output", "")
    if case.argv is not None:
        if rc != 2:
            return f"exit {rc} (not 2): {output.strip()[-300:]}"
        text = output
    else:
        if rc != "typed":
            return f"{rc}: {result.get('msg', '')[:300]}"
        text = result["msg"] + "\n" + output
    if UNCLEAR.search(text):
        return f"unclear error: {text.strip()[-300:]}"
    if not re.search(case.expect, text, re.S):
        return f"message does not match {case.expect!r}: {text.strip()[-300:]}"
    changed = sorted(k for k in set(before) | set(after) if before.get(k) != after.get(k))
    if changed:
        return f"files changed: {changed[:5]}"
    return None


def run(cases: list[Case], jobs: int, only: str | None, pattern: str | None, verbose: bool) -> list[dict]:
    """Runs ``cases`` on ``jobs`` workers; one record per case."""
    env = dict(os.environ, CORPUS_ONLY=only or "", CORPUS_K=pattern or "", PYTHONUNBUFFERED="1")
    env.setdefault("RAYON_NUM_THREADS", "1")
    tmp = Path(tempfile.mkdtemp(prefix="r2s2r-corpus-"))
    records: list[dict | None] = [None] * len(cases)
    prepared: dict[int, tuple[Path, dict[str, str]]] = {}
    todo = list(range(len(cases)))[::-1]
    workers = [_Worker(env) for _ in range(max(1, min(jobs, len(cases))))]
    done = 0

    def finish(i: int, result: dict) -> None:
        nonlocal done
        root, before = prepared.pop(i)
        after = snapshot(root)
        case = cases[i]
        why = result.get("why") or judge(case, result, before, after)
        records[i] = {"name": case.name, "row": case.row, "ok": why is None, "why": why}
        done += 1
        if verbose or why:
            print(f"{'ok  ' if why is None else 'FAIL'} {case.name}" + (f": {why}" if why else ""), flush=True)
        shutil.rmtree(root, ignore_errors=True)

    def feed(w: _Worker) -> None:
        while todo:
            i = todo.pop()
            root = tmp / f"{i:04d}"
            d = root / "a" / "b" / "case"
            d.mkdir(parents=True)
            try:
                argv = _fill(cases[i], d)
            except Exception as e:  # noqa: BLE001 - a broken case is reported, not fatal
                prepared[i] = (root, {})
                finish(i, {"why": f"setup failed: {type(e).__name__}: {e}"})
                continue
            root.with_suffix(".argv").write_text(json.dumps(argv))
            before = snapshot(root)
            prepared[i] = (root, before)
            w.give(i, root)
            return
        w.case = None

    try:
        for w in workers:
            feed(w)
        while any(w.case is not None for w in workers):
            busy = [w for w in workers if w.case is not None]
            ready, _, _ = select.select([w.results for w in busy], [], [], 0.5)
            for w in busy:
                if w.results in ready:
                    line = w.results.readline()
                    if line:
                        result = json.loads(line)
                        finish(result["index"], result)
                        feed(w)
                        continue
                    code = w.proc.wait()
                    why = f"crash: the worker died (exit {code})"
                elif time.monotonic() - w.started > cases[w.case].timeout:
                    why = f"hang: no answer in {cases[w.case].timeout:g} s"
                else:
                    continue
                i = w.case
                w.kill()
                finish(i, {"why": why})
                workers[workers.index(w)] = nw = _Worker(env)
                feed(nw)
    finally:
        for w in workers:
            if w.proc.poll() is None:
                w.proc.stdin.close()
                w.proc.wait(timeout=30)
        shutil.rmtree(tmp, ignore_errors=True)
    return [r for r in records if r is not None]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--only", help="run only cases_ONLY.py (or the cases of this .py file)")
    p.add_argument("-k", dest="pattern", help="run only the cases whose name matches this regex")
    p.add_argument("-j", "--jobs", type=int, default=2, help="worker processes (default 2)")
    p.add_argument("-v", "--verbose", action="store_true", help="a line per case, passed or not")
    p.add_argument("--list", action="store_true", help="list the cases and their rows, run nothing")
    p.add_argument("--json", help="write the records to this file")
    p.add_argument("--worker", type=int, help=argparse.SUPPRESS)
    a = p.parse_args(argv)
    if a.worker is not None:
        worker(a.worker)
        return 0
    cases = load_cases(a.only, a.pattern)
    if a.list:
        for c in cases:
            print(f"{c.row:13} {c.name}")
        print(f"{len(cases)} cases")
        return 0
    t = time.monotonic()
    records = run(cases, a.jobs, a.only, a.pattern, a.verbose)
    bad = [r for r in records if not r["ok"]]
    rows = Counter(r["row"] for r in records)
    print(
        f"{len(records) - len(bad)} of {len(records)} bad inputs refused cleanly in {time.monotonic() - t:.0f} s "
        f"({', '.join(f'{k} {v}' for k, v in sorted(rows.items()))})"
    )
    if a.json:
        Path(a.json).write_text(json.dumps(records, indent=1))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
