"""Train the 3-plane ConvONet on occupancy samples from train scenes (CleanRL order: args, data, model, loop).

Each object of each train scene is observed with the sensing pipeline (same rig and noise as
reconstruction), its cloud filtered and normalized by Algorithm 2, and query points labelled
by the ground-truth mesh in that frame. The samples are cached by content key. The loss is
ConvONet's: binary cross-entropy on logits, summed over a sample's points, averaged over the
batch; the model kept is the one with the best validation IoU (threshold 0.2, uniform points).
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F

from agents.convonet.model import ConvONet, ConvONetConfig
from agents.progress import progress as show


@dataclass
class TrainArgs:
    scenes: str
    out: str
    cache_dir: str
    steps: int = 1000
    batch: int = 8
    query_points: int = 1024
    lr: float = 1e-3
    val_every: int = 250
    val_fraction: float = 0.1
    noise: str = "kinect"
    seed: int = 0
    threads: int = 1
    config: ConvONetConfig = ConvONetConfig()


def load_samples(args: TrainArgs) -> dict:
    """The occupancy samples of ``args.scenes``, from the cache when the scenes have not changed."""
    from r2s2r import reconstruct

    h = hashlib.sha256()
    for name in sorted(os.listdir(args.scenes)):
        if name.endswith(".json"):
            with open(os.path.join(args.scenes, name), "rb") as f:
                h.update(f.read())
    h.update(json.dumps({"noise": args.noise, "seed": args.seed, "q": 4096, "c": 3000, "v": 1}).encode())
    path = os.path.join(args.cache_dir, f"occupancy-{h.hexdigest()[:16]}.npz")
    if os.path.exists(path):
        with np.load(path) as z:
            return {k: z[k] for k in z.files}
    d = reconstruct.training_samples(
        args.scenes, noise=args.noise, seed=args.seed, cloud_points=3000, query_points=4096
    )
    d["categories"] = np.array(d["categories"])
    os.makedirs(args.cache_dir, exist_ok=True)
    tmp = path + ".tmp.npz"
    np.savez_compressed(tmp, **d)
    os.replace(tmp, path)
    return d


def iou(logits: torch.Tensor, occ: torch.Tensor, threshold: float = 0.2) -> torch.Tensor:
    """Per-sample IoU of ``sigmoid(logits) >= threshold`` against ``occ``."""
    pred = logits >= float(np.log(threshold) - np.log(1 - threshold))
    inter = (pred & occ).sum(-1).float()
    union = (pred | occ).sum(-1).float().clamp(min=1)
    return inter / union


def progress(step: int, total: int, msg: str, t0: float) -> None:
    """The convonet progress line."""
    show("convonet", step, total, msg, t0)


def train(args: TrainArgs) -> dict:
    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    rng = np.random.default_rng(args.seed)
    data = load_samples(args)
    clouds = torch.from_numpy(data["clouds"])
    points = torch.from_numpy(data["points"])
    occ = torch.from_numpy(data["occupancy"])
    n = clouds.shape[0]
    if n < 4:
        raise ValueError(f"scenes: {args.scenes} gives only {n} object samples; need at least 4")
    order = rng.permutation(n)
    n_val = max(1, int(round(args.val_fraction * n)))
    val, tr = order[:n_val], order[n_val:]
    uniform = points.shape[1] // 2  # the first half of each sample's queries are uniform

    net = ConvONet(args.config)
    opt = torch.optim.Adam(net.parameters(), lr=args.lr)
    best = {"val_iou": -1.0, "step": 0}
    best_state = None
    t0 = time.time()
    msg = ""
    for step in range(1, args.steps + 1):
        net.train()
        idx = torch.from_numpy(rng.choice(tr, size=min(args.batch, len(tr)), replace=False))
        q = torch.from_numpy(rng.integers(0, points.shape[1], size=(len(idx), args.query_points)))
        p = torch.gather(points[idx], 1, q.unsqueeze(-1).expand(-1, -1, 3))
        o = torch.gather(occ[idx], 1, q).float()
        ci = torch.from_numpy(rng.integers(0, clouds.shape[1], size=(len(idx), args.config.input_points)))
        cl = torch.gather(clouds[idx], 1, ci.unsqueeze(-1).expand(-1, -1, 3))
        logits = net(p, cl)
        loss = F.binary_cross_entropy_with_logits(logits, o, reduction="none").sum(-1).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
        if step % args.val_every == 0 or step == args.steps:
            v = validate(net, clouds[val], points[val, :uniform], occ[val, :uniform])
            if v > best["val_iou"]:
                best = {"val_iou": v, "step": step}
                best_state = {k: t.detach().clone() for k, t in net.state_dict().items()}
            msg = f"loss {loss.item():.1f} val IoU {v:.3f} (best {best['val_iou']:.3f})"
        progress(step, args.steps, msg, t0)
    ckpt = {
        "config": args.config.to_dict(),
        "state_dict": best_state,
        "val_iou": best["val_iou"],
        "step": best["step"],
        "samples": int(n),
        "seed": args.seed,
    }
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    tmp = args.out + ".tmp"
    torch.save(ckpt, tmp)
    os.replace(tmp, args.out)
    return {
        "out": args.out,
        "val_iou": best["val_iou"],
        "step": best["step"],
        "samples": int(n),
        "seconds": time.time() - t0,
    }


@torch.no_grad()
def validate(net: ConvONet, clouds: torch.Tensor, points: torch.Tensor, occ: torch.Tensor) -> float:
    net.eval()
    out = []
    for i in range(0, clouds.shape[0], 16):
        cl = clouds[i : i + 16, : net.cfg.input_points]
        out.append(iou(net(points[i : i + 16], cl), occ[i : i + 16]))
    return float(torch.cat(out).mean())
