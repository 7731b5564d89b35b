"""The question of Table VI: CGN trained on labels made with the Panda hand against labels
made with the xArm gripper (both in ConvONet replicas), both executed with the xArm gripper.
The paper's answer, in the real world: a Panda-trained CGN fails with the xArm (0.0), one
trained on xArm labels in replicas succeeds (0.93)."""

from __future__ import annotations

import os

from r2s2r_agents import pipeline
from r2s2r_agents.experiments.common import Context, cell, finish, markdown_table, pm, train_and_evaluate
from r2s2r_agents.report import bar_plot

HELP = "labels made with the Panda hand against labels made with the xArm gripper, executed with the xArm"
PAPER = {"panda": "0.0 (0.0), ACRONYM-trained CGN", "xarm": "0.93 (0.25)"}


def run(ctx: Context) -> list[dict]:
    rows = []
    for sid in ctx.scene_ids[: ctx.size.scenes]:
        rep = pipeline.replica(ctx.work, ctx.scene(sid), "convonet", seed=ctx.seed)
        labs = {}
        for gripper in ("panda", "xarm"):
            ctx.say(f"{sid}: labels with {gripper}")
            labs[gripper] = pipeline.labels(ctx.work, rep, ctx.label_settings(gripper=gripper))
        ctx.say(f"{sid}: train cgn on each, side by side, evaluate with xarm")
        ctx.train_all([("cgn", [lab], {}) for lab in labs.values()])
        for gripper, lab in labs.items():
            rows += [{"labels": gripper, **r} for r in train_and_evaluate(ctx, "cgn", [lab], [sid], gripper="xarm")]

    def table(agg):
        body = [[f"{g} labels", pm(cell(agg, labels=g)), PAPER[g]] for g in ("panda", "xarm")]
        return markdown_table(["CGN trained on", "success with the xArm", "paper (real world)"], body)

    agg = finish(
        ctx,
        rows,
        ["labels"],
        table,
        [
            "The paper's Panda arm is CGN trained on ACRONYM (17.7 M Panda grasps); ours is CGN trained on Panda "
            "labels in the same replicas, which isolates the gripper from the dataset.",
        ],
    )
    groups = {g: {"CGN": cell(agg, labels=g)} for g in ("panda", "xarm")}
    bar_plot(os.path.join(ctx.out, "gripper-transfer.png"), groups, "success with xArm", "Gripper transfer")
    return agg
