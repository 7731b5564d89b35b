"""``r2s2r experiment``: the paper's experiments, one module each in ``r2s2r_agents.experiments``;
this layer only parses."""

from __future__ import annotations

import os

from r2s2r.cli import args


def add_parser(sub) -> None:
    from r2s2r._r2s2r import NOISE_MODELS

    p = sub.add_parser(
        "experiment",
        help="run one of the paper's experiments",
        description="The paper's questions, answered with this implementation. reconstruction: replicas of every "
        "test scene by each method, scored per object against "
        "the ground-truth meshes by ConvONet's protocol (Chamfer-L1 and F-score at 1% in units of the object's "
        "largest extent, volumetric IoU on uniform points, normal consistency).",
    )
    verbs = p.add_subparsers(dest="experiment", metavar="EXPERIMENT", required=True)
    r = verbs.add_parser("reconstruction", help="reconstruction quality of convonet, retrieval, hull and gt")
    r.add_argument("--scenes", required=True, help="directory of test scenes")
    r.add_argument("--methods", default="convonet,retrieval,hull,gt", help="comma-separated (default all four)")
    r.add_argument("--checkpoint", default=None, help="ConvONet checkpoint (default: the shipped one)")
    r.add_argument("--train-scenes", default=None, help="retrieval database: objects of these scenes")
    r.add_argument("--per-category", type=args.count, default=8, help="retrieval database size without --train-scenes")
    r.add_argument("--metrics-points", type=args.count, default=100_000, help="samples per metric (default 100000)")
    r.add_argument(
        "--noise", choices=NOISE_MODELS, default="kinect", help="depth noise (default kinect, the paper's sensor)"
    )
    r.add_argument("--pictures", type=args.count, default=3, help="scenes drawn beside their replicas (default 3)")
    r.add_argument("--seed", type=args.seed, default=0, help="noise seed; scene k uses seed + k (default 0)")
    r.add_argument("--out", required=True, help="output directory")
    r.set_defaults(run=run_reconstruction)
    for name, (help_text, description) in GRASPING.items():
        g = verbs.add_parser(name, help=help_text, description=description)
        g.add_argument("--quick", action="store_true", help="the CI size: one scene, tiny labels and training")
        g.add_argument(
            "--scenes",
            default=None,
            help="test scenes (default: the shipped scenes/default; generalization at full size generates 30)",
        )
        g.add_argument(
            "--count",
            type=args.count,
            default=None,
            metavar="N",
            help="test scenes to use, the first N in name order (default: 1 with --quick, else 5)",
        )
        g.add_argument("--work", default=None, help="stage cache shared between runs (default OUT/work)")
        g.add_argument("--seed", type=args.seed, default=0, help="seed of every stage (default 0)")
        g.add_argument("--ray", default=None, metavar="local|auto|ADDRESS", help="label on Ray (same results)")
        g.add_argument(
            "--allow-contact",
            action="store_true",
            help="evaluate by VGN's evaluation protocol: only a gripper in collision at the pre-grasp pose fails, "
            "and contacts on the way in are left to the physics (default: the labeller's rule, which also fails "
            "an open gripper that intersects the scene at the grasp pose)",
        )
        g.add_argument("--out", required=True, help="output directory: NAME.csv, NAME.md, NAME.png")
        g.set_defaults(run=run_grasping, experiment=name)


#: The grasping experiments: name -> (help, description); the code is agents/experiments/.
GRASPING = {
    "baselines": (
        "CGN and VGN trained on ground truth, ConvONet and retrieval replicas (Tables I, II)",
        "For each test scene and each of gt, convonet and retrieval: build the replica, label it, train CGN and "
        "VGN on its labels (one model per scene), and score each in the original scene. Also executes the "
        "labels themselves. Full: 5 scenes x 3 seeds, 600 candidates x 5 trials, CGN 300 and VGN 150 steps; about "
        "11-17 min per scene on 2 cores (measured with --count 3: 33-50 min; 5 min more with --allow-contact on "
        "the cached models).",
    ),
    "labelling": (
        "mean-success labels against one-trial labels (Table IV)",
        "CGN trained on ConvONet-replica labels from K=5 trials (positive at mean >= 0.7) and from one trial. "
        "Full: 9 min on 2 cores for 3 scenes after baselines (which trains the 5-trial arm), about 15 min for 5.",
    ),
    "vgn-negatives": (
        "VGN with and without negatives for unannotated voxels (Table V)",
        "VGN trained on ground-truth-scene labels with the all-voxel loss (unannotated voxels negative) and "
        "with the sparse loss. Full: 14 min on 2 cores for 3 scenes after baselines, about 25 min for 5.",
    ),
    "categories": (
        "success per object category, VGN on ConvONet replicas (Table III)",
        "VGN trained per scene on ConvONet-replica labels, success split by category. Full: 1 min after baselines "
        "(its VGN models are the same), about 25 min alone.",
    ),
    "generalization": (
        "CGN trained on 5, 10, 20, 29 held-out replicas, and rearranged scenes (Fig. 6)",
        "CGN trained on N other scenes' replicas (test scene held out), on the test scene's own replica, and that "
        "model in the rearranged scene. Full: 30 generated scenes, about 5 h on 2 cores (labelling dominates).",
    ),
    "gripper-transfer": (
        "Panda labels against xArm labels, both executed with the xArm (Table VI)",
        "CGN trained on ConvONet-replica labels made with the Panda hand and with the xArm gripper, both "
        "scored with the xArm gripper. Full: 9 min on 2 cores for 3 scenes after baselines, about 15 min for 5.",
    ),
}


def run_grasping(args) -> int:
    from r2s2r import scenes, shipped
    from r2s2r_agents.experiments import EXPERIMENTS
    from r2s2r_agents.experiments.common import context

    module = EXPERIMENTS[args.experiment]
    if args.scenes is None:
        args.scenes = os.fspath(shipped.scenes())
        need = getattr(module, "scenes_needed", lambda quick: 0)(args.quick)
        if need > len([f for f in os.listdir(args.scenes) if f.endswith(".json")]):
            work = args.work or os.path.join(args.out, "work")
            args.scenes = os.path.join(work, f"scenes-test-{need}-{args.seed}")
            if not os.path.isdir(args.scenes):
                scenes.generate("test", need, args.seed, args.scenes)
    ctx = context(args.experiment, args)
    agg = module.run(ctx)
    with open(os.path.join(args.out, f"{args.experiment}.md")) as f:
        print(f.read(), end="")
    return 0 if agg else 1


def run_reconstruction(args) -> int:
    from r2s2r_agents.experiments import reconstruction

    reconstruction.run(args)
    return 0
