"""Tables I and II: CGN and VGN trained on the labels of ground-truth scenes, of ConvONet
replicas and of retrieval replicas, one model per scene, each scored in its original scene.

A third row per method executes the replica's labels themselves in the original scene (no
network): how well the labels transfer before any learning.
"""

from __future__ import annotations

import os

from r2s2r_agents import evaluate as ev
from r2s2r_agents import pipeline
from r2s2r_agents.experiments.common import Context, cell, finish, markdown_table, pm, train_and_evaluate
from r2s2r_agents.report import bar_plot

HELP = "CGN and VGN trained on ground truth, ConvONet replicas and retrieval replicas (Tables I, II)"
METHODS = ("gt", "convonet", "retrieval")
#: The paper's numbers (mean (std) grasp success), Tables I and II.
PAPER = {
    ("gt", "cgn"): "0.77 (0.16)",
    ("gt", "vgn"): "0.10 (0.04)",
    ("convonet", "cgn"): "0.76 (0.15)",
    ("convonet", "vgn"): "0.34 (0.14)",
    ("retrieval", "cgn"): "0.66 (0.10), best of 5 epoch counts",
}


def run(ctx: Context) -> list[dict]:
    rows = []
    for sid in ctx.scene_ids[: ctx.size.scenes]:
        labs = {}
        for method in METHODS:
            ctx.say(f"{sid}: {method} replica, labels")
            rep = pipeline.replica(ctx.work, ctx.scene(sid), method, seed=ctx.seed)
            labs[method] = pipeline.labels(ctx.work, rep, ctx.label_settings())
        ctx.say(f"{sid}: train cgn and vgn on each method's labels, side by side")
        ctx.train_all([(net, [lab], {}) for lab in labs.values() for net in ("cgn", "vgn")])
        for method, lab in labs.items():
            for net in ("cgn", "vgn"):
                ctx.say(f"{sid}: {method} -> train {net}, evaluate")
                rows += [{"method": method, "network": net, **r} for r in train_and_evaluate(ctx, net, [lab], [sid])]
            direct = ev.evaluate(pipeline.labels_policy(lab), ctx.eval_args([sid]))
            rows += [{"method": method, "network": "labels", **r} for r in direct]

    def table(agg):
        body = []
        for m in METHODS:
            body.append(
                [m]
                + [pm(cell(agg, method=m, network=n)) for n in ("cgn", "vgn", "labels")]
                + [PAPER.get((m, "cgn"), "-"), PAPER.get((m, "vgn"), "-")]
            )
        header = ["labels from", "CGN", "VGN", "labels, no network", "paper CGN", "paper VGN"]
        return markdown_table(header, body)

    agg = finish(
        ctx,
        rows,
        ["method", "network"],
        table,
        [
            "One network per scene, trained on that scene's labels only (the paper overfits per scene).",
            "`labels, no network` executes the labelled candidates, best mean success first, in the original scene.",
            "The paper's retrieval baseline reconstructs from RGB-D trajectories; ours fits every train-split mesh "
            "of the object's category to its observed cloud (24 rotations, then scale, yaw and planar shift) and "
            "keeps the one of least RMS point-to-mesh distance.",
        ],
    )
    groups = {m: {n: cell(agg, method=m, network=n) for n in ("cgn", "vgn", "labels")} for m in METHODS}
    bar_plot(
        os.path.join(ctx.out, "baselines.png"), groups, "grasp success", "Trained on replicas, scored in the scene"
    )
    return agg
