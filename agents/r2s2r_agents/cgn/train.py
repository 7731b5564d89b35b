"""Train Contact-GraspNet on r2s2r label files (CleanRL order: args, data, model, loop).

Each step draws ``batch`` scenes, subsamples each cloud to ``points`` with a seeded generator,
centres it, and fits the paper's loss (top-k BCE + 10 ADD-S + width-bin BCE) at the network's
predicted points. Adam at ``lr``, decayed to a tenth over the run (the paper's 1e-3 -> 1e-4).
"""

from __future__ import annotations

import os
import time
from dataclasses import asdict, dataclass, field

import numpy as np
import torch

from r2s2r_agents.cgn.dataset import load_targets, sample
from r2s2r_agents.cgn.loss import LossConfig, cgn_loss
from r2s2r_agents.cgn.model import CGNConfig, ContactGraspNet, gather
from r2s2r_agents.checkpoint import check_loss, check_training
from r2s2r_agents.progress import progress as show
from r2s2r_agents.report import save_torch_atomic

FORMAT = "r2s2r-cgn"
VERSION = 1


@dataclass
class TrainArgs:
    labels: list[str]
    out: str
    steps: int = 1000
    batch: int = 1
    lr: float = 1e-3
    points: int | None = None  # input points per cloud; None = config.input_points
    seed: int = 0
    threads: int = 1
    log_every: int = 50
    config: CGNConfig = field(default_factory=CGNConfig)
    loss: LossConfig = field(default_factory=LossConfig)


def progress(step: int, total: int, msg: str, t0: float) -> None:
    """The cgn progress line."""
    show("cgn", step, total, msg, t0)


def make_batch(scenes, picks, n: int, rng: np.random.Generator) -> dict:
    """Stacked subsampled clouds and per-point targets of the scenes ``picks``."""
    items = [sample(scenes[j], n, rng) for j in picks]
    t = lambda k: torch.from_numpy(np.stack([it[k] for it in items]))  # noqa: E731
    return {
        "points": t("points").float(),
        "positive": t("positive"),
        "approach": t("approach").float(),
        "baseline": t("baseline").float(),
        "width": t("width").float(),
        "grasps": [torch.from_numpy(it["grasps"]).float() for it in items],
    }


def at_predictions(batch: dict, idx: torch.Tensor) -> dict:
    """The batch's per-point targets at the network's predicted points ``idx`` (B, M)."""
    one = lambda x: gather(x.unsqueeze(-1), idx).squeeze(-1)  # noqa: E731
    return {
        "positive": one(batch["positive"]),
        "approach": gather(batch["approach"], idx),
        "baseline": gather(batch["baseline"], idx),
        "width": one(batch["width"]),
        "grasps": batch["grasps"],
    }


def save_checkpoint(path: str, net: ContactGraspNet, args: TrainArgs, extra: dict) -> None:
    """Write the checkpoint atomically (tmp file, then rename)."""
    train_args = {k: v for k, v in asdict(args).items() if k not in ("config", "loss")}
    train_args["labels"] = [os.fspath(p) for p in args.labels]
    train_args["out"] = os.fspath(args.out)
    train_args["loss"] = asdict(args.loss)
    ckpt = {
        "format": FORMAT,
        "version": VERSION,
        "config": net.cfg.to_dict(),
        "train": train_args,
        "state_dict": net.state_dict(),
        **extra,
    }
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    save_torch_atomic(ckpt, path)


def train(args: TrainArgs) -> dict:
    """Fit a network on ``args.labels`` and save it to ``args.out``; returns the loss history,
    seconds, checkpoint path and final metrics."""
    check_training(args.steps, args.lr, batch=args.batch)
    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    rng = np.random.default_rng(args.seed)
    if not args.labels:
        raise ValueError("labels: no label files given")
    cfg = args.config
    n = args.points or cfg.input_points
    scenes = [load_targets(p, crop=cfg.crop) for p in args.labels]

    net = ContactGraspNet(cfg)
    opt = torch.optim.Adam(net.parameters(), lr=args.lr)
    sched = torch.optim.lr_scheduler.LambdaLR(opt, lambda s: 0.1 ** (s / max(1, args.steps)))
    history: list[dict] = []
    window: list[dict] = []
    t0 = time.time()
    msg = ""
    for step in range(1, args.steps + 1):
        net.train()
        picks = rng.integers(0, len(scenes), size=args.batch)
        batch = make_batch(scenes, picks, n, rng)
        out = net(batch["points"])
        target = at_predictions(batch, out["idx"])
        losses = cgn_loss(out, target, args.loss, cfg.width_bins, cfg.max_width)
        check_loss(losses["loss"], step)
        opt.zero_grad()
        losses["loss"].backward()
        opt.step()
        sched.step()
        row = {k: v.item() for k, v in losses.items()}
        row["positives"] = int(target["positive"].sum())
        window.append(row)
        if step % args.log_every == 0 or step == args.steps:
            mean = {k: float(np.mean([r[k] for r in window])) for k in window[0]}
            history.append({"step": step, **mean})
            window = []
            msg = f"loss {mean['loss']:.3f} (bce {mean['score']:.3f} adds {mean['adds']:.4f} width {mean['width']:.3f})"
        progress(step, args.steps, msg, t0)
    seconds = time.time() - t0
    final = history[-1] if history else {}
    save_checkpoint(args.out, net, args, {"final": final, "steps": args.steps})
    return {
        "out": os.fspath(args.out),
        "history": history,
        "seconds": seconds,
        "seconds_per_step": seconds / max(1, args.steps),
        "final": final,
        "parameters": sum(p.numel() for p in net.parameters()),
    }
