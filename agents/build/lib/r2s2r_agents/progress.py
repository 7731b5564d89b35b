"""The training loops' progress line on stderr."""

from __future__ import annotations

import sys
import time

#: Redraw the line in place on a terminal. Off in processes that share the terminal with
#: another progress line (see :func:`lines_only`), which would overwrite each other.
REDRAW = True


def lines_only() -> None:
    """Print whole progress lines every 5% instead of redrawing one, in this process."""
    global REDRAW
    REDRAW = False


def progress(name: str, step: int, total: int, msg: str, t0: float) -> None:
    """One progress line for ``name`` on stderr: redrawn on a terminal, every 5% otherwise."""
    redraw = REDRAW and sys.stderr.isatty()
    if not redraw and step != total and step % max(1, total // 20):
        return
    w = 30
    done = int(w * step / total)
    el = time.time() - t0
    eta = el / max(step, 1) * (total - step)
    sys.stderr.write(f"\r  {name} [{'=' * done}{' ' * (w - done)}] {step}/{total} ({el:.0f}s, eta {eta:.0f}s) {msg}")
    if step == total or not redraw:
        sys.stderr.write("\n")
    sys.stderr.flush()
