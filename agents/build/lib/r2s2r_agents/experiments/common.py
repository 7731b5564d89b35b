"""What every experiment shares: its size (quick or full), one cell of the loop (replica ->
labels -> trained network -> evaluation), and the writing of NAME.csv, NAME.md and plots."""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass, field, replace

from r2s2r_agents import evaluate as ev
from r2s2r_agents import pipeline
from r2s2r_agents.report import markdown_table, pm, write_atomic, write_csv


@dataclass
class Size:
    """How big an experiment runs. ``quick`` is sized for CI; ``full`` is the documented setting."""

    scenes: int
    seeds: int
    candidates: int
    trials: int
    cgn_steps: int
    vgn_steps: int
    grasps_per_object: int
    #: Training-set sizes of the generalization experiment (replicas of other scenes).
    train_sizes: list[int] = field(default_factory=list)
    #: "quick" or "full", as the reports name it.
    name: str = "full"


QUICK = Size(
    scenes=1,
    seeds=1,
    candidates=96,
    trials=3,
    cgn_steps=10,
    vgn_steps=6,
    grasps_per_object=1,
    train_sizes=[1, 2],
    name="quick",
)
#: The documented setting: 5 scenes x 3 evaluation seeds, on the demo's labels and training
#: schedule. On two CPU cores one VGN step at batch 32 takes about 2.4 s and one CGN step 0.6 s,
#: so the earlier 1000 candidates with 1500 CGN and 600 VGN steps per model came to about 45 min
#: per scene and method: some 12 h for Table I alone.
FULL = Size(
    scenes=5,
    seeds=3,
    candidates=600,
    trials=5,
    cgn_steps=300,
    vgn_steps=150,
    grasps_per_object=2,
    train_sizes=[5, 10, 20, 29],
)


@dataclass
class Context:
    """An experiment's run: its size, scene set, work directory (the stage cache) and output."""

    name: str
    size: Size
    scenes: str
    out: str
    work: pipeline.Work
    seed: int = 0
    scene_ids: list[str] = field(default_factory=list)
    #: Evaluate under VGN's evaluation protocol (``EvalArgs.allow_contact``).
    allow_contact: bool = False
    started: float = field(default_factory=time.perf_counter)

    def scene(self, sid: str) -> str:
        """The path of scene ``sid``."""
        return os.path.join(self.scenes, f"{sid}.json")

    def label_settings(self, **kw) -> pipeline.LabelSettings:
        """The size's label settings, with overrides (``trials``, ``gripper``, ...)."""
        base = pipeline.LabelSettings(candidates=self.size.candidates, trials=self.size.trials, seed=self.seed)
        return replace(base, **kw)

    def steps(self, network: str) -> int:
        """Training steps of ``network`` at this size."""
        return self.size.cgn_steps if network == "cgn" else self.size.vgn_steps

    def eval_args(
        self, scene_ids: list[str], variant: str = "original", gripper: str = "panda", network: str = "labels"
    ) -> ev.EvalArgs:
        """Evaluation of ``scene_ids`` at this size, with ``network``'s collision filtering."""
        return ev.EvalArgs(
            collision_filter=pipeline.PLANNED[network],
            scenes=self.scenes,
            scene_ids=scene_ids,
            variant=variant,
            gripper=gripper,
            seeds=[self.seed + k for k in range(self.size.seeds)],
            grasps_per_object=self.size.grasps_per_object,
            allow_contact=self.allow_contact,
            progress=False,
        )

    def train_args(self, network: str, steps: int | None = None, **extra) -> dict:
        """``pipeline.train``'s settings for ``network`` at this size: one place, so that
        :meth:`train_all` and :func:`train_and_evaluate` name the same cached checkpoint."""
        return {"steps": steps or self.steps(network), "seed": self.seed, **extra}

    def train_all(self, jobs: list[tuple[str, list[str], dict]]) -> None:
        """Trains every ``(network, label_files, extra train_args)`` at this size side by side,
        so that :func:`train_and_evaluate` then finds each checkpoint in the stage cache."""
        pipeline.train_side_by_side(self.work, [(n, files, self.train_args(n, **a)) for n, files, a in jobs])

    def say(self, msg: str) -> None:
        """A progress line on stderr, with the elapsed time."""
        print(f"[{self.name} {time.perf_counter() - self.started:6.0f} s] {msg}", file=sys.stderr, flush=True)


def context(name: str, args) -> Context:
    """The context of an ``r2s2r experiment NAME`` invocation."""
    size = QUICK if args.quick else FULL
    count = getattr(args, "count", None)
    if count is not None:
        if count < 1:
            raise ValueError(f"--count: {count}, expected at least 1 scene")
        size = replace(size, scenes=count)
    scenes = args.scenes
    ids = sorted(os.path.splitext(f)[0] for f in os.listdir(scenes) if f.endswith(".json"))
    if not ids:
        raise FileNotFoundError(f"--scenes: {scenes} holds no scene .json files")
    os.makedirs(args.out, exist_ok=True)
    work = pipeline.Work(args.work or os.path.join(args.out, "work"), progress=False, ray=getattr(args, "ray", None))
    allow = bool(getattr(args, "allow_contact", False))
    return Context(name, size, scenes, args.out, work, seed=args.seed, scene_ids=ids, allow_contact=allow)


def train_and_evaluate(
    ctx: Context,
    network: str,
    label_files: list[str],
    scene_ids: list[str],
    *,
    variant: str = "original",
    gripper: str = "panda",
    steps: int | None = None,
    **train_args,
) -> list[dict]:
    """Trains ``network`` on ``label_files`` and scores it in ``scene_ids``; evaluation rows."""
    ck = pipeline.train(ctx.work, network, label_files, **ctx.train_args(network, steps, **train_args))
    policy = pipeline.policy(network, ck)
    return ev.evaluate(policy, ctx.eval_args(scene_ids, variant, gripper, network))


def aggregate(rows: list[dict], keys: list[str]) -> list[dict]:
    """Mean and std of the per-episode success over the rows of each condition ``keys``."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault(tuple(r[k] for k in keys), []).append(r)
    out = []
    for cond, rs in groups.items():
        per_episode = ev.success_by_scene(rs).values()
        m, s = ev.mean_std(per_episode)
        out.append(
            {
                **dict(zip(keys, cond, strict=True)),
                "success_mean": m,
                "success_std": s,
                "episodes": len(per_episode),
                "attempts": len(rs),
            }
        )
    return out


def finish(ctx: Context, rows: list[dict], keys: list[str], table, notes: list[str]) -> list[dict]:
    """Writes NAME_attempts.csv (every attempt), NAME.csv (per condition, mean and std over
    episodes) and NAME.md, whose table ``table(agg)`` builds from the per-condition rows."""
    if not rows:
        raise ValueError(f"{ctx.name}: no grasp attempts were made (no scenes or no visible objects)")
    write_csv(os.path.join(ctx.out, f"{ctx.name}_attempts.csv"), rows)
    agg = aggregate(rows, keys)
    write_csv(os.path.join(ctx.out, f"{ctx.name}.csv"), agg)
    md = [f"# Experiment `{ctx.name}` ({ctx.size.name})", "", table(agg), ""]
    md += [
        f"Scenes: {', '.join(sorted({r['scene'] for r in rows}))} of `{ctx.scenes}`; "
        f"{ctx.size.seeds} evaluation seed(s); mean (std) over episodes (scene x seed). "
        f"Labels: {ctx.size.candidates} candidates x {ctx.size.trials} trials; "
        f"CGN {ctx.size.cgn_steps} and VGN {ctx.size.vgn_steps} training steps. "
        + ("Contacts on the approach left to the physics (VGN's evaluation protocol). " if ctx.allow_contact else "")
        + f"Wall time {time.perf_counter() - ctx.started:.0f} s.",
        "",
    ]
    md += [f"- {n}" for n in notes]
    write_atomic(os.path.join(ctx.out, f"{ctx.name}.md"), "\n".join(md) + "\n")
    ctx.say(f"wrote {ctx.name}.csv, {ctx.name}.md")
    return agg


def cell(agg: list[dict], **cond) -> tuple[float, float]:
    """(mean, std) of the aggregated condition ``cond``; NaN when absent."""
    for r in agg:
        if all(r.get(k) == v for k, v in cond.items()):
            return r["success_mean"], r["success_std"]
    return float("nan"), float("nan")


__all__ = [
    "FULL",
    "QUICK",
    "Context",
    "Size",
    "aggregate",
    "cell",
    "context",
    "finish",
    "markdown_table",
    "pm",
    "train_and_evaluate",
]
