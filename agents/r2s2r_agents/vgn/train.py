"""Train VGN on r2s2r label files (CleanRL order: args, data, model, loop).

A sample is one object-centred 40³ grid of a label file with every candidate inside it annotated
(``dataset``); the loss is VGN's with the paper's all-voxel negatives by default (``loss``). Adam
at VGN's lr 3e-4. No validation split: the caller holds out scenes. The last weights are saved.
"""

from __future__ import annotations

import os
import time
from dataclasses import asdict, dataclass, field

import numpy as np
import torch

from r2s2r_agents.checkpoint import check_loss, check_training
from r2s2r_agents.progress import progress as show
from r2s2r_agents.report import save_torch_atomic
from r2s2r_agents.vgn.dataset import VGNDataset, collate
from r2s2r_agents.vgn.loss import vgn_loss
from r2s2r_agents.vgn.model import VGN, VGNConfig


@dataclass
class TrainArgs:
    labels: list[str]
    out: str
    steps: int = 1000
    batch: int = 32
    lr: float = 3e-4
    negatives: bool = True
    pos_weight: float = 1.0
    augment: bool = False
    prior_init: bool = True
    seed: int = 0
    threads: int = 1
    config: VGNConfig = field(default_factory=VGNConfig)


def progress(step: int, total: int, msg: str, t0: float) -> None:
    """The vgn progress line."""
    show("vgn", step, total, msg, t0)


def train(args: TrainArgs) -> dict:
    """Fit VGN to ``args.labels`` and write the checkpoint ``args.out``; returns the loss history and timing."""
    check_training(args.steps, args.lr, batch=args.batch)
    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    torch.use_deterministic_algorithms(True)
    rng = np.random.default_rng(args.seed)
    data = VGNDataset([os.fspath(p) for p in args.labels], augment=args.augment, seed=args.seed)
    n = len(data)
    # Without augmentation the samples never change: build them once.
    fixed = None if args.augment else collate([data[i] for i in range(n)])

    net = VGN(args.config)
    if args.prior_init:
        # Start the quality bias at the log-odds of the positive rate over the BCE's support
        # (RetinaNet's prior init): with all-voxel negatives that rate is ~1e-3, and Adam at
        # lr 3e-4 would otherwise spend thousands of steps just moving the bias from 0 to -7.
        ref = fixed if fixed is not None else collate([data[i] for i in range(n)])
        support = torch.ones_like(ref["mask"]) if args.negatives else ref["mask"]
        rate = float((ref["label"] * support).sum() / support.sum().clamp(min=1))
        rate = args.pos_weight * rate / (args.pos_weight * rate + 1 - rate)  # the weighted BCE's optimum
        rate = min(max(rate, 1e-6), 1 - 1e-6)
        with torch.no_grad():
            net.heads.bias[0] = float(np.log(rate / (1 - rate)))
    opt = torch.optim.Adam(net.parameters(), lr=args.lr)
    history = []
    t0 = time.time()
    for step in range(1, args.steps + 1):
        idx = rng.choice(n, size=min(args.batch, n), replace=False)
        if fixed is None:
            batch = collate([data[int(i)] for i in idx])
        else:
            batch = {k: v[torch.from_numpy(idx)] for k, v in fixed.items()}
        q, quat, w = net(batch["grid"])
        loss, parts = vgn_loss(q, quat, w, batch, negatives=args.negatives, pos_weight=args.pos_weight)
        check_loss(loss, step)
        opt.zero_grad()
        loss.backward()
        opt.step()
        history.append(loss.item())
        progress(step, args.steps, f"loss {loss.item():.4f} (q {parts['quality']:.4f} rot {parts['rotation']:.3f})", t0)
    seconds = time.time() - t0
    train_args = {**asdict(args), "labels": [os.fspath(p) for p in args.labels], "out": os.fspath(args.out)}
    train_args.pop("config")
    ckpt = {
        "format": "r2s2r-vgn",
        "version": 1,
        "config": args.config.to_dict(),
        "train": train_args,
        "state_dict": net.state_dict(),
    }
    out = os.fspath(args.out)
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    save_torch_atomic(ckpt, out)
    return {"out": out, "loss": history, "seconds": seconds, "samples": n}
