"""Reconstruction quality (the paper's Real2Sim comparison): replicas of every test scene by
each method, scored per object against the ground-truth meshes by ConvONet's protocol
(Chamfer-L1 and F-score at 1 % of the object's largest extent, volumetric IoU, normal
consistency), with the time per object and stage."""

from __future__ import annotations

import csv
import io
import os
import sys

from r2s2r_agents.report import write_atomic

COLUMNS = ["method", "category", "n", "chamfer_l1", "iou", "fscore_1pct", "normal_consistency"]
METRICS = COLUMNS[3:]


def aggregate(rows: list[dict]) -> list[dict]:
    """Means per (method, category) and per method over all categories ("all")."""
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in rows:
        groups.setdefault((r["method"], r["category"]), []).append(r)
        groups.setdefault((r["method"], "all"), []).append(r)
    out = []
    for (m, c), rs in sorted(groups.items()):
        row = {"method": m, "category": c, "n": len(rs)}
        for k in METRICS:
            vals = [r[k] for r in rs if r[k] is not None and r[k] == r[k]]
            row[k] = sum(vals) / len(vals) if vals else float("nan")
        out.append(row)
    return out


def markdown(table: list[dict]) -> str:
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    for r in table:
        lines.append(
            f"| {r['method']} | {r['category']} | {r['n']} | " + " | ".join(f"{r[k]:.4f}" for k in METRICS) + " |"
        )
    return "\n".join(lines) + "\n"


def run(args) -> list[dict]:
    """Runs the experiment with the settings of ``r2s2r experiment reconstruction`` (an argparse
    namespace) and writes OUT/reconstruction.csv and .md; returns the aggregated table."""
    from r2s2r import reconstruct

    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    for m in methods:
        if m not in reconstruct.METHODS:
            raise ValueError(f"--methods: unknown method {m!r} (expected {', '.join(reconstruct.METHODS)})")
    files = sorted(f for f in os.listdir(args.scenes) if f.endswith(".json"))
    if not files:
        raise FileNotFoundError(f"{args.scenes}: holds no scene .json files")
    os.makedirs(args.out, exist_ok=True)
    model = reconstruct.occupancy_model(args.checkpoint) if "convonet" in methods else None
    rows = []
    notes = []
    seconds: dict[str, list[float]] = {}
    total = len(files) * len(methods)
    done = 0
    for k, f in enumerate(files):
        scene = os.path.join(args.scenes, f)
        for m in methods:
            r = reconstruct.reconstruct(
                scene,
                os.path.join(args.out, "replicas", m),
                method=m,
                model=model,
                train_scenes=args.train_scenes,
                per_category=args.per_category,
                cache_dir=os.path.join(args.out, "cache"),
                metrics_points=args.metrics_points,
                noise=args.noise,
                seed=args.seed + k,
            )
            notes += [f"{r['scene']} {m}: {n}" for n in r["notes"]]
            per = max(1, len(r["objects"]))
            stages = r["stage_seconds"]
            seconds.setdefault(m, []).append(
                (r["seconds"] / per, stages["clouds"] / per, stages["shape"] / per, stages["decompose"] / per)
            )
            for o in r["objects"]:
                rows.append({"method": m, "category": o["category"], **{k2: o[k2] for k2 in METRICS}})
            if m == "convonet" and k < args.pictures:
                reconstruct.show_replica(scene, r["replica"], os.path.join(args.out, f"{r['scene']}_convonet.png"))
            done += 1
            print(f"\r  reconstruction [{done}/{total}] {r['scene']} {m}", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    table = aggregate(rows)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    w.writeheader()
    for r in table:
        w.writerow({k: (f"{v:.6f}" if isinstance(v, float) else v) for k, v in r.items()})
    write_atomic(os.path.join(args.out, "reconstruction.csv"), buf.getvalue())
    md = "# Reconstruction quality\n\n" + markdown(table)
    md += (
        "\nChamfer-L1 and the F-score threshold (1 %) are in units of each object's largest extent; "
        "IoU on uniform points of the padded unit cube; objects left out of a replica score IoU 0.\n"
    )
    md += (
        "\n## Time per object (median over scenes, s)\n\n"
        "| method | s/object | clouds | shape | decomposition |\n|---|---|---|---|---|\n"
    )
    for m, v in seconds.items():
        med = [sorted(col)[len(col) // 2] for col in zip(*v)]
        md += f"| {m} | " + " | ".join(f"{x:.3f}" for x in med) + " |\n"
    md += (
        "\ns/object: the replica's wall time over its objects. The stages are each one's own seconds: "
        "clouds, then shape (the method's world-frame mesh; for convonet encoding, MISE, isosurface and "
        "placement) and simplification to the replica's face budget, then decomposition (VHACD). "
        "Simplification and decomposition run on a second thread beside the next object's shape, so the "
        "stages add up to more than s/object.\n"
    )
    if notes:
        md += "\n## Notes\n\n" + "".join(f"- {n}\n" for n in notes)
    write_atomic(os.path.join(args.out, "reconstruction.md"), md)
    print(markdown([r for r in table if r["category"] == "all"]), end="")
    print(f"wrote {os.path.join(args.out, 'reconstruction.csv')} and reconstruction.md")
    return table
