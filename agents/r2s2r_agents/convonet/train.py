"""Train the 3-plane ConvONet on occupancy samples from train scenes (CleanRL order: args, data, model, loop).

Each object of each train scene is observed with the sensing pipeline (same rig and noise as
reconstruction), its cloud filtered and normalized by Algorithm 2, and query points labelled
by the ground-truth mesh in that frame; ``observations`` independent noise draws of every scene
give that many samples per object. The samples are cached by content key. Batches are turned
by a random quarter turn about the gravity axis and mirrored at random: both map the
axis-aligned normalization box onto itself, so a turned sample is still an exact one. The loss
is ConvONet's: binary cross-entropy on logits, summed over a sample's points, averaged over the
batch, under a cosine learning-rate decay. Validation objects are held out with all their
observations; the model kept is the one with the best validation IoU (threshold 0.2, uniform
points).
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import time
from dataclasses import asdict, dataclass

import numpy as np
import torch
import torch.nn.functional as F

from r2s2r_agents.checkpoint import check_config, check_loss, check_training
from r2s2r_agents.convonet.model import ConvONet, ConvONetConfig
from r2s2r_agents.progress import progress as show
from r2s2r_agents.report import save_torch_atomic, write_atomic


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
    observations: int = 1
    augment: bool = True
    val_fraction: float = 0.1
    noise: str = "kinect"
    seed: int = 0
    threads: int = 1
    config: ConvONetConfig = ConvONetConfig()


def load_samples(args: TrainArgs) -> dict:
    """The occupancy samples of ``args.scenes``, ``args.observations`` noise draws stacked (draw-major)."""
    scenes = hashlib.sha256()
    for name in sorted(os.listdir(args.scenes)):
        if name.endswith(".json"):
            with open(os.path.join(args.scenes, name), "rb") as f:
                scenes.update(f.read())
    draws = [load_observation(args, scenes.copy(), args.seed + k) for k in range(args.observations)]
    return {key: np.concatenate([d[key] for d in draws]) for key in draws[0]}


def load_observation(args: TrainArgs, h, seed: int) -> dict:
    """The occupancy samples of noise draw ``seed``, from the cache when the scenes have not
    changed; ``h`` is a sha256 of the scene files, extended here into the cache key."""
    from r2s2r import reconstruct

    h.update(json.dumps({"noise": args.noise, "seed": seed, "q": 4096, "c": 3000, "v": 1}).encode())
    path = os.path.join(args.cache_dir, f"occupancy-{h.hexdigest()[:16]}.npz")
    if os.path.exists(path):
        with np.load(path) as z:
            return {k: z[k] for k in z.files}
    d = reconstruct.training_samples(args.scenes, noise=args.noise, seed=seed, cloud_points=3000, query_points=4096)
    d["categories"] = np.array(d["categories"])
    os.makedirs(args.cache_dir, exist_ok=True)
    buf = io.BytesIO()
    np.savez_compressed(buf, **d)
    write_atomic(path, buf.getvalue())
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
    check_training(args.steps, args.lr, batch=args.batch, observations=args.observations, val_every=args.val_every)
    check_config("train --config", "convonet", args.config.to_dict())
    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    rng = np.random.default_rng(args.seed)
    data = load_samples(args)
    clouds = torch.from_numpy(data["clouds"])
    points = torch.from_numpy(data["points"])
    occ = torch.from_numpy(data["occupancy"])
    n = clouds.shape[0]
    objects = n // args.observations
    if objects < 4:
        raise ValueError(f"scenes: {args.scenes} gives only {objects} object samples; need at least 4")
    order = rng.permutation(objects)
    n_val = max(1, int(round(args.val_fraction * objects)))
    # Draw-major stacking: sample k·objects + i is object i's k-th observation.
    val = order[:n_val]
    tr = (order[n_val:][None, :] + objects * np.arange(args.observations)[:, None]).ravel()
    uniform = points.shape[1] // 2  # the first half of each sample's queries are uniform

    net = ConvONet(args.config)
    opt = torch.optim.Adam(net.parameters(), lr=args.lr)
    decay = torch.optim.lr_scheduler.CosineAnnealingLR(opt, args.steps)
    best = {"val_iou": -1.0, "step": 0}
    best_state = None
    history = []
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
        if args.augment:
            turn = torch.from_numpy(box_symmetries(rng, len(idx)))
            p, cl = p @ turn, cl @ turn
        logits = net(p, cl)
        loss = F.binary_cross_entropy_with_logits(logits, o, reduction="none").sum(-1).mean()
        check_loss(loss, step)
        opt.zero_grad()
        loss.backward()
        opt.step()
        decay.step()
        if step % args.val_every == 0 or step == args.steps:
            v = validate(net, clouds[val], points[val, :uniform], occ[val, :uniform])
            history.append({"step": step, "loss": loss.item(), "val_iou": v})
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
        "train": {k: v for k, v in asdict(args).items() if k not in ("scenes", "out", "cache_dir", "config")},
    }
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    save_torch_atomic(ckpt, args.out)
    return {
        "out": args.out,
        "val_iou": best["val_iou"],
        "step": best["step"],
        "samples": int(n),
        "seconds": time.time() - t0,
        "history": history,
    }


def box_symmetries(rng: np.random.Generator, n: int) -> np.ndarray:
    """``n`` random row-vector transforms (3, 3) float32: a quarter turn about z, then a mirror of x half the time."""
    k = rng.integers(0, 4, size=n)
    mirror = rng.integers(0, 2, size=n)
    c = np.round(np.cos(k * np.pi / 2))
    s = np.round(np.sin(k * np.pi / 2))
    m = np.zeros((n, 3, 3), dtype=np.float32)
    # Row-vector convention (p @ m): the first two columns are the turn's rows, then x flips.
    m[:, 0, 0], m[:, 0, 1], m[:, 1, 0], m[:, 1, 1], m[:, 2, 2] = c, s, -s, c, 1.0
    m[:, :, 0] *= np.where(mirror == 1, -1.0, 1.0)[:, None]
    return m


@torch.no_grad()
def validate(net: ConvONet, clouds: torch.Tensor, points: torch.Tensor, occ: torch.Tensor) -> float:
    net.eval()
    out = []
    for i in range(0, clouds.shape[0], 16):
        cl = clouds[i : i + 16, : net.cfg.input_points]
        out.append(iou(net(points[i : i + 16], cl), occ[i : i + 16]))
    return float(torch.cat(out).mean())
