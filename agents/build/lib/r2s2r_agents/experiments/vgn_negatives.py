"""Table V: VGN trained with the loss over every voxel, unannotated voxels negative (the
paper's modification), against VGN's sparse loss at annotated voxels only. Labels from the
ground-truth scene, as in the paper; scored in the scene."""

from __future__ import annotations

import os

from r2s2r_agents import pipeline
from r2s2r_agents.experiments.common import Context, cell, finish, markdown_table, pm, train_and_evaluate
from r2s2r_agents.report import bar_plot

HELP = "VGN with and without negatives for unannotated voxels (Table V)"
PAPER = {True: "60.0", False: "34.0"}


def run(ctx: Context) -> list[dict]:
    rows = []
    for sid in ctx.scene_ids[: ctx.size.scenes]:
        lab = pipeline.labels(ctx.work, ctx.scene(sid), ctx.label_settings())
        ctx.train_all([("vgn", [lab], {"negatives": neg}) for neg in (True, False)])
        for neg in (True, False):
            ctx.say(f"{sid}: train vgn negatives={neg}, evaluate")
            rows += [{"negatives": neg, **r} for r in train_and_evaluate(ctx, "vgn", [lab], [sid], negatives=neg)]

    def table(agg):
        body = [
            ["with negative labels (loss over all voxels)", pm(cell(agg, negatives=True)), PAPER[True]],
            ["without (loss at annotated voxels only)", pm(cell(agg, negatives=False)), PAPER[False]],
        ]
        return markdown_table(["unannotated voxels", "VGN grasp success", "paper (%)"], body)

    agg = finish(ctx, rows, ["negatives"], table, ["The paper reports percentages with no std."])
    groups = {("with" if n else "without"): {"VGN": cell(agg, negatives=n)} for n in (True, False)}
    bar_plot(os.path.join(ctx.out, "vgn-negatives.png"), groups, "grasp success", "VGN: negatives for unannotated")
    return agg
