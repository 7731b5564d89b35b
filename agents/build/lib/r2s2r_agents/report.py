"""Tables and plots for experiment and demo reports: CSV, markdown and PNG, written atomically."""

from __future__ import annotations

import csv
import io
import math
import os


def write_atomic(path: str | os.PathLike, data: str | bytes) -> None:
    """Write ``data`` (text as UTF-8) to ``path`` through the core's atomic write (a uniquely named
    temporary sibling, then a rename), so a reader never sees half of it."""
    from r2s2r import _r2s2r

    _r2s2r.write_atomic(os.fspath(path), data.encode() if isinstance(data, str) else data)


def save_torch_atomic(obj, path: str | os.PathLike) -> None:
    """``torch.save`` of ``obj`` to ``path``, written atomically."""
    import torch

    buf = io.BytesIO()
    torch.save(obj, buf)
    write_atomic(path, buf.getvalue())


def write_csv(path: str, rows: list[dict], columns: list[str] | None = None) -> None:
    """Rows as CSV; floats with six decimals."""
    columns = columns or (list(rows[0]) if rows else [])
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n", extrasaction="ignore")
    w.writeheader()
    for r in rows:
        w.writerow({k: (f"{v:.6f}" if isinstance(v, float) else v) for k, v in r.items()})
    write_atomic(path, buf.getvalue())


def pm(mean_std: tuple[float, float]) -> str:
    """``0.76 (0.15)``, the paper's way of writing mean and std; ``-`` for none."""
    m, s = mean_std
    return "-" if m != m else f"{m:.2f} ({s:.2f})"


def markdown_table(header: list[str], rows: list[list]) -> str:
    """A GitHub markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def bar_plot(path: str, groups: dict[str, dict[str, tuple[float, float]]], ylabel: str, title: str) -> None:
    """Grouped bars with std error bars: ``groups[group][series] = (mean, std)``; a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(groups)
    series = sorted({s for g in groups.values() for s in g})
    width = 0.8 / max(1, len(series))
    fig, ax = plt.subplots(figsize=(max(4.0, 1.2 * len(names) + 2), 3.2), dpi=120)
    for k, s in enumerate(series):
        xs = [i + (k - (len(series) - 1) / 2) * width for i in range(len(names))]
        ms = [groups[g].get(s, (math.nan, 0.0))[0] for g in names]
        ss = [groups[g].get(s, (math.nan, 0.0))[1] for g in names]
        ax.bar(xs, ms, width, yerr=ss, capsize=3, label=s)
    ax.set_xticks(range(len(names)), names)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    if len(series) > 1:
        ax.legend(fontsize=8)
    _save(fig, path)


def line_plot(path: str, xs: list, lines: dict[str, list[tuple[float, float]]], xlabel: str, title: str) -> None:
    """Lines with std bands: ``lines[name][i] = (mean, std)`` at ``xs[i]``; a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4.8, 3.2), dpi=120)
    for name, vals in lines.items():
        m = [v[0] for v in vals]
        s = [v[1] for v in vals]
        ax.errorbar(xs[: len(m)], m, yerr=s, marker="o", capsize=3, label=name)
    ax.set_ylim(0, 1.05)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("grasp success")
    ax.set_title(title)
    ax.legend(fontsize=8)
    _save(fig, path)


def _save(fig, path: str) -> None:
    """A matplotlib figure as a PNG, atomically."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    write_atomic(path, buf.getvalue())
