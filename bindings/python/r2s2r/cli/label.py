"""``r2s2r label``: grasp labels by noisy physics trials in a scene or replica."""

from __future__ import annotations

from r2s2r.cli import args


def add_parser(sub) -> None:
    from r2s2r._r2s2r import MAX_CAMERAS, NOISE_MODELS, LabelConfig

    p = sub.add_parser(
        "label",
        help="sample grasp candidates on a scene or replica and label them by noisy trials",
        description="Samples collision-free grasp candidates on the objects of a scene or replica (antipodal "
        "contact pairs, or VGN-style surface points), simulates each one TRIALS times in rapier with planner "
        "noise, and labels it positive when its mean success is at least THRESHOLD (the paper's 0.7). Writes "
        "one .npz with the candidates, every trial's outcome, the labels, and the networks' training inputs "
        "(a fused point cloud and TSDFs rendered from the scene with the given camera rig and noise). "
        "Finished chunks are kept in OUT.partial/: after Ctrl-C, the same command resumes.",
    )
    p.add_argument("scene", help="a scene or replica .json file")
    p.add_argument("--gripper", default="panda", help="a shipped gripper name or a folder with URDF + manifest.json")
    c = LabelConfig()
    t, rig = c.labels, c.observe["rig"]
    p.add_argument(
        "--candidates", type=args.count, default=c.candidates, help=f"candidate slots (default {c.candidates})"
    )
    p.add_argument(
        "--trials", type=args.count, default=t["trials"], help=f"noisy trials per candidate, K (default {t['trials']})"
    )
    p.add_argument(
        "--threshold",
        type=args.fraction,
        default=t["threshold"],
        help=f"mean success for a positive (default {t['threshold']})",
    )
    p.add_argument("--sampler", choices=["antipodal", "vgn", "mixed"], default="antipodal", help="candidate sampler")
    p.add_argument(
        "--cameras",
        type=args.bounded(1, MAX_CAMERAS),
        default=rig["count"],
        help=f"ring cameras for the training inputs (default {rig['count']})",
    )
    noise = c.observe["noise"]["kind"]
    p.add_argument("--noise", choices=NOISE_MODELS, default=noise, help=f"their depth noise (default {noise})")
    scale = c.trial["planner"]["noise_scale"]
    p.add_argument(
        "--planner-noise", type=args.finite, default=scale, help=f"planner noise scale, 0 = none (default {scale})"
    )
    p.add_argument("--chunk", type=args.count, default=c.chunk, help=f"candidates per saved chunk (default {c.chunk})")
    p.add_argument("--seed", type=args.seed, default=0, help="seed of candidates, trials and sensor noise (default 0)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument(
        "--ray",
        default=None,
        metavar="local|auto|ADDRESS",
        help="run the chunks as Ray tasks: local starts a cluster here, auto joins the running one "
        "(the same bytes as a local run; needs pip install 'r2s2r[ray]')",
    )
    p.add_argument("--out", required=True, help="the labels .npz to write (atomically)")
    p.set_defaults(run=run)


def run(args) -> int:
    from r2s2r.label import label

    r = label(
        args.scene,
        args.out,
        gripper=args.gripper,
        seed=args.seed,
        progress=not args.quiet,
        candidates=args.candidates,
        trials=args.trials,
        threshold=args.threshold,
        sampler=args.sampler,
        cameras=args.cameras,
        noise=args.noise,
        chunk=args.chunk,
        planner={"noise_scale": args.planner_noise},
        ray=args.ray,
    )
    reasons = ", ".join(f"{k} {v}" for k, v in r["reasons"].items() if v)
    print(
        f"wrote {r['out']}: scene {r['scene']} ({r['method']}), {r['candidates']} candidates x {r['trials']} trials, "
        f"{r['positives']} positive at {r['threshold']}"
    )
    print(f"trials: {reasons}")
    print(f"{r['seconds']:.1f} s on {r['threads']} threads, {r['ms_per_labelled_grasp']:.1f} ms per labelled grasp")
    return 0
