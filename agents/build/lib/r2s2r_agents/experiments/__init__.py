"""The paper's experiments, one module each: ``run(ctx)`` answers one question with our
implementation and writes NAME.csv, NAME.md and its plot into ``ctx.out``."""

from r2s2r_agents.experiments import baselines, categories, generalization, gripper_transfer, labelling, vgn_negatives

#: Experiment name (the CLI's) to module.
EXPERIMENTS = {
    "baselines": baselines,
    "labelling": labelling,
    "vgn-negatives": vgn_negatives,
    "categories": categories,
    "generalization": generalization,
    "gripper-transfer": gripper_transfer,
}
