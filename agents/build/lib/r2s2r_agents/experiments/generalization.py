"""Fig. 6: CGN trained on the replicas of N other scenes (the test scene held out), against CGN
trained on the test scene's own replica ("test"), and that model scored after the objects are
rearranged ("rearrange"). Scored in the test scenes."""

from __future__ import annotations

import os

from r2s2r_agents import pipeline
from r2s2r_agents.experiments.common import Context, cell, finish, markdown_table, pm, train_and_evaluate
from r2s2r_agents.report import line_plot

HELP = "CGN trained on 5, 10, 20 and 29 held-out replicas, and the rearranged setting (Fig. 6)"


def scenes_needed(quick: bool) -> int:
    """Scenes the experiment needs: the largest training set plus the held-out test scene."""
    from r2s2r_agents.experiments.common import FULL, QUICK

    return max((QUICK if quick else FULL).train_sizes) + 1


def run(ctx: Context) -> list[dict]:
    sizes = [n for n in ctx.size.train_sizes if n < len(ctx.scene_ids)]
    if not sizes:
        raise ValueError(f"--scenes: {len(ctx.scene_ids)} scenes leave no held-out training set")
    tests = ctx.scene_ids[: ctx.size.scenes]
    labels = {}

    def label_of(sid):
        if sid not in labels:
            ctx.say(f"{sid}: convonet replica, labels")
            rep = pipeline.replica(ctx.work, ctx.scene(sid), "convonet", seed=ctx.seed)
            labels[sid] = pipeline.labels(ctx.work, rep, ctx.label_settings())
        return labels[sid]

    rows = []
    for sid in tests:
        others = [s for s in ctx.scene_ids if s != sid]
        ctx.say(f"{sid}: train cgn on its own replica and on {sizes} other replicas, side by side")
        ctx.train_all([("cgn", [label_of(sid)], {})] + [("cgn", [label_of(s) for s in others[:n]], {}) for n in sizes])
        for variant in ("original", "rearranged"):
            ctx.say(f"{sid}: train cgn on its own replica, evaluate {variant}")
            got = train_and_evaluate(ctx, "cgn", [label_of(sid)], [sid], variant=variant)
            rows += [{"training": "test" if variant == "original" else "rearrange", **r} for r in got]
        for n in sizes:
            ctx.say(f"{sid}: train cgn on {n} other replicas, evaluate")
            got = train_and_evaluate(ctx, "cgn", [label_of(s) for s in others[:n]], [sid])
            rows += [{"training": str(n), **r} for r in got]

    def table(agg):
        order = [str(n) for n in sizes] + ["rearrange", "test"]
        return markdown_table(["CGN trained on"] + order, [["success"] + [pm(cell(agg, training=t)) for t in order]])

    agg = finish(
        ctx,
        rows,
        ["training"],
        table,
        [
            "N: replicas of N other scenes, the test scene held out. rearrange: trained on the test scene's replica, "
            "scored after its objects are rearranged (seeded). test: trained and scored on the test scene.",
            "The paper shows this as a plot (Fig. 6) without numbers: success grows with N and with how closely the "
            "training replicas resemble the test scene.",
        ],
    )
    xs = [str(n) for n in sizes] + ["rearrange", "test"]
    line_plot(
        os.path.join(ctx.out, "generalization.png"),
        xs,
        {"CGN": [cell(agg, training=x) for x in xs]},
        "training replicas",
        "Generalization",
    )
    return agg
