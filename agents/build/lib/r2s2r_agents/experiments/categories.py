"""Table III: grasp success per object category of VGN trained on ConvONet replicas (one model
per scene), scored in the original scene."""

from __future__ import annotations

import os

from r2s2r_agents import pipeline
from r2s2r_agents.experiments.common import Context, finish, markdown_table, pm, train_and_evaluate
from r2s2r_agents.report import bar_plot

HELP = "success per object category of VGN trained on ConvONet replicas (Table III)"
CATEGORIES = ("bottle", "can", "bowl", "mug")
PAPER = {"bottle": "0.22 (0.2)", "can": "0.31 (0.2)", "bowl": "0.42 (0.3)", "mug": "0.41 (0.3)"}


def run(ctx: Context) -> list[dict]:
    rows, labs = [], {}
    for sid in ctx.scene_ids[: ctx.size.scenes]:
        ctx.say(f"{sid}: convonet replica, labels")
        rep = pipeline.replica(ctx.work, ctx.scene(sid), "convonet", seed=ctx.seed)
        labs[sid] = pipeline.labels(ctx.work, rep, ctx.label_settings())
    ctx.say("train vgn on each scene's labels, side by side, evaluate")
    ctx.train_all([("vgn", [lab], {}) for lab in labs.values()])
    for sid, lab in labs.items():
        rows += train_and_evaluate(ctx, "vgn", [lab], [sid])

    def table(agg):
        by = {r["category"]: (r["success_mean"], r["success_std"]) for r in agg}
        body = [
            ["ours"] + [pm(by.get(c, (float("nan"), 0.0))) for c in CATEGORIES],
            ["paper"] + [PAPER[c] for c in CATEGORIES],
        ]
        return markdown_table(["VGN on ConvONet replicas"] + list(CATEGORIES), body)

    agg = finish(
        ctx,
        rows,
        ["category"],
        table,
        [
            "Per category: the success of that category's attempts in each episode, mean (std) over episodes "
            "where the category appears. A category absent from the scenes shows `-`.",
        ],
    )
    groups = {r["category"]: {"VGN": (r["success_mean"], r["success_std"])} for r in agg}
    bar_plot(os.path.join(ctx.out, "categories.png"), groups, "grasp success", "VGN per category")
    return agg
