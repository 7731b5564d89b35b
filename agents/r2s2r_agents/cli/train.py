"""``r2s2r train``: train the learned models of the pipeline: ConvONet (reconstruction), and the
grasp networks CGN and VGN on label files."""

from __future__ import annotations

import json
import os

from r2s2r.cli import args


def add_parser(sub) -> None:
    from r2s2r._r2s2r import NOISE_MODELS

    p = sub.add_parser(
        "train",
        help="train a network: convonet (reconstruction), cgn or vgn (grasps)",
        description="convonet: observes every object of the train scenes with the sensing pipeline (same rig "
        "and noise as reconstruction), normalizes each cloud by Algorithm 2, labels query points with the "
        "ground-truth mesh, caches these samples, and trains the 3-plane ConvONet, keeping the best "
        "validation IoU. The defaults reproduce the shipped scenes/models/convonet.pt.",
    )
    verbs = p.add_subparsers(dest="model", metavar="MODEL", required=True)
    c = verbs.add_parser("convonet", help="the 3-plane ConvONet occupancy model")
    c.add_argument(
        "--scenes", default=None, help="train scenes (default: generate --count train scenes into the cache)"
    )
    c.add_argument(
        "--count",
        type=args.count,
        default=80,
        help="train scenes to generate without --scenes (default 80, as the paper)",
    )
    c.add_argument(
        "--steps",
        type=args.count,
        default=14000,
        help="optimizer steps (default 14000: 81 min on one core of this host)",
    )
    c.add_argument("--batch", type=args.count, default=8, help="objects per batch (default 8)")
    c.add_argument(
        "--lr", type=args.positive, default=1e-3, help="Adam learning rate, decayed by a cosine (default 1e-3)"
    )
    c.add_argument(
        "--observations",
        type=args.count,
        default=3,
        help="independent noisy observations of each train scene (default 3)",
    )
    c.add_argument("--no-augment", action="store_true", help="no random quarter turns and mirrors about the z axis")
    c.add_argument("--plane-resolution", type=args.count, default=32, help="feature plane cells per side (default 32)")
    c.add_argument("--unet-depth", type=args.count, default=3, help="UNet levels (default 3)")
    c.add_argument("--unet-filters", type=args.count, default=16, help="UNet filters at the first level (default 16)")
    c.add_argument("--val-every", type=args.count, default=500, help="steps between validations (default 500)")
    c.add_argument(
        "--threads",
        type=args.count,
        default=1,
        help="torch threads (default 1: on shared cores, 2 threads ran 10x slower)",
    )
    c.add_argument(
        "--noise", choices=NOISE_MODELS, default="kinect", help="depth noise (default kinect, the paper's sensor)"
    )
    c.add_argument("--cache", default=None, help="cache directory (default ~/.cache/r2s2r/convonet)")
    c.add_argument("--seed", type=args.seed, default=0, help="seed of scenes, noise, split and weights (default 0)")
    c.add_argument("--out", required=True, help="checkpoint to write (atomically)")
    c.set_defaults(run=run_convonet)
    for net, title, steps, lr in [
        ("cgn", "Contact-GraspNet (PointNet++ in plain torch, sized for CPU)", 1500, 1e-3),
        ("vgn", "VGN (3D conv on 40³ TSDFs; the loss over every voxel by default)", 600, 3e-4),
    ]:
        g = verbs.add_parser(
            net,
            help=f"{title} on label files",
            description=f"Trains {title} on the "
            "label files of `r2s2r label` (their candidates, labels and rendered inputs).",
        )
        g.add_argument("labels", nargs="+", help="label .npz files")
        g.add_argument("--steps", type=args.count, default=steps, help=f"optimizer steps (default {steps})")
        g.add_argument("--lr", type=args.positive, default=lr, help=f"Adam learning rate (default {lr:g})")
        if net == "vgn":
            g.add_argument(
                "--no-negatives",
                action="store_true",
                help="VGN's sparse loss at annotated voxels only (the paper's ablation)",
            )
        g.add_argument("--seed", type=args.seed, default=0, help="seed of sampling and weights (default 0)")
        g.add_argument("--out", required=True, help="checkpoint to write (atomically), with its config")
        g.set_defaults(run=run_grasp_network, network=net)


def run_convonet(args) -> int:
    from r2s2r import scenes
    from r2s2r_agents.checkpoint import check_config, check_training
    from r2s2r_agents.convonet.model import ConvONetConfig
    from r2s2r_agents.convonet.train import TrainArgs, train

    # Before any scene is generated or sample rendered: a bad setting is refused in a second.
    check_training(
        args.steps,
        args.lr,
        batch=args.batch,
        observations=args.observations,
        val_every=args.val_every,
        count=args.count,
        threads=args.threads,
    )
    check_config(
        "train convonet",
        "convonet",
        {"plane_resolution": args.plane_resolution, "unet_depth": args.unet_depth, "unet_filters": args.unet_filters},
    )
    cache = args.cache or os.path.join(os.path.expanduser("~"), ".cache", "r2s2r", "convonet")
    scene_dir = args.scenes
    if scene_dir is None:
        scene_dir = os.path.join(cache, f"train-scenes-{args.count}-{args.seed}")
        if not os.path.isdir(scene_dir):
            scenes.generate("train", args.count, args.seed, scene_dir)
    r = train(
        TrainArgs(
            scenes=scene_dir,
            out=args.out,
            cache_dir=cache,
            steps=args.steps,
            batch=args.batch,
            lr=args.lr,
            noise=args.noise,
            seed=args.seed,
            threads=args.threads,
            observations=args.observations,
            augment=not args.no_augment,
            val_every=args.val_every,
            config=ConvONetConfig(
                plane_resolution=args.plane_resolution, unet_depth=args.unet_depth, unet_filters=args.unet_filters
            ),
        )
    )
    print(json.dumps(r))
    return 0


def run_grasp_network(args) -> int:
    from r2s2r_agents.checkpoint import check_training
    from r2s2r_agents.pipeline import trainer as network_trainer

    check_training(args.steps, args.lr)
    for f in args.labels:
        if not os.path.exists(f):
            raise FileNotFoundError(f"labels: {f} does not exist")
    trainer = network_trainer(args.network)
    extra = {"negatives": not args.no_negatives} if args.network == "vgn" else {}
    r = trainer.train(
        trainer.TrainArgs(labels=list(args.labels), out=args.out, steps=args.steps, lr=args.lr, seed=args.seed, **extra)
    )
    print(json.dumps({k: v for k, v in r.items() if not isinstance(v, list)}))
    return 0
