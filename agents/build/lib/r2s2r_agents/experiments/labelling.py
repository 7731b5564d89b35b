"""Table IV: labels from the mean success of K noisy trials (positive at >= 0.7) against labels
from one trial, both on ConvONet replicas, with CGN trained on each and scored in the scene."""

from __future__ import annotations

import os

from r2s2r_agents import pipeline
from r2s2r_agents.experiments.common import Context, cell, finish, markdown_table, pm, train_and_evaluate
from r2s2r_agents.report import bar_plot

HELP = "mean-success labels (K trials, >= 0.7) against one-trial labels (Table IV)"
PAPER = {"mean": "0.76 (0.15)", "one": "0.716 (0.09)"}


def run(ctx: Context) -> list[dict]:
    rows = []
    modes = {"mean": ctx.size.trials, "one": 1}
    for sid in ctx.scene_ids[: ctx.size.scenes]:
        rep = pipeline.replica(ctx.work, ctx.scene(sid), "convonet", seed=ctx.seed)
        labs = {}
        for mode, k in modes.items():
            ctx.say(f"{sid}: labels with {k} trial(s)")
            labs[mode] = pipeline.labels(ctx.work, rep, ctx.label_settings(trials=k))
        ctx.say(f"{sid}: train cgn on each, side by side, evaluate")
        ctx.train_all([("cgn", [lab], {}) for lab in labs.values()])
        for mode, lab in labs.items():
            rows += [{"labels": mode, **r} for r in train_and_evaluate(ctx, "cgn", [lab], [sid])]

    def table(agg):
        body = [
            [f"mean success of {ctx.size.trials} trials >= 0.7", pm(cell(agg, labels="mean")), PAPER["mean"]],
            ["one execution trial", pm(cell(agg, labels="one")), PAPER["one"]],
        ]
        return markdown_table(["labelling", "CGN grasp success", "paper"], body)

    agg = finish(ctx, rows, ["labels"], table, ["Same candidates (same seed) in both arms; only the trials differ."])
    groups = {m: {"CGN": cell(agg, labels=m)} for m in modes}
    bar_plot(os.path.join(ctx.out, "labelling.png"), groups, "grasp success", "Labels: mean of K trials vs one")
    return agg
