"""The native vector env: N grasp envs stepped in parallel in Rust (rayon), one call per step."""

from __future__ import annotations

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from r2s2r.envs import _core
from r2s2r.envs.grasp_env import PROTOCOL_VERSION, R2S2RGraspEnv

# The single env's keyword arguments, with its (the core's) defaults: written once, there.
_KEYWORDS = _core.keyword_only(R2S2RGraspEnv.__init__)


class R2S2RGraspVectorEnv(_core.PickleByReplay, VectorEnv):
    """``num_envs`` copies of :class:`R2S2RGraspEnv` (same keyword arguments) behind one Rust
    batch. Every step runs all grasps in parallel. By default finished sub-envs reset in the
    same step (``AutoresetMode.SAME_STEP``, for training), their last observation and info under
    ``info["final_obs"]`` and ``info["final_info"]``; ``autoreset_mode="disabled"`` (for
    evaluation) leaves the resets to ``reset(options={"reset_mask": m})`` or ``reset(seed=[...])``.
    Sub-env i is seeded with ``seed + i`` (or the i-th seed of a list), and then runs the same
    episodes as ``R2S2RGraspEnv.reset(seed=seed + i)``. It pickles and deep-copies as the single
    env does, every sub-env's episode replayed.
    """

    metadata = {
        "render_modes": ["rgb_array", "depth_array"],
        "render_fps": 4,
        "autoreset_mode": AutoresetMode.SAME_STEP,
        "protocol_version": PROTOCOL_VERSION,
    }

    def __init__(
        self,
        num_envs: int,
        *,
        max_episode_steps: int | None = None,
        autoreset_mode: str | AutoresetMode = AutoresetMode.SAME_STEP,
        **kwargs,
    ):
        # kwargs are R2S2RGraspEnv's keyword arguments (the signature shows them): binding them
        # refuses a misspelt name and fills in the core's defaults.
        bound = _KEYWORDS.bind(**kwargs)
        bound.apply_defaults()
        args = bound.arguments
        _core.check_render_mode(args["render_mode"], self.metadata["render_modes"])
        if max_episode_steps is not None:
            raise ValueError("max_episode_steps: episodes end by the task's own rules; leave it None")
        names = {"same_step": AutoresetMode.SAME_STEP, "disabled": AutoresetMode.DISABLED}
        mode = names.get(autoreset_mode, autoreset_mode)
        if mode not in names.values():
            raise ValueError(f"autoreset_mode: {autoreset_mode!r}, expected 'same_step' or 'disabled'")
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        self.num_envs = int(num_envs)
        self.render_mode = args["render_mode"]
        self._render_size = tuple(int(v) for v in args["render_size"])
        # What rebuilds the core on unpickling; the rest of the state pickles as it is.
        self._kwargs = _core.core_arguments(args)
        self._core = _core.build(self.num_envs, **self._kwargs)
        spec = self._core.spec()
        self.single_observation_space = _core.observation_space(spec)
        self.single_action_space = _core.action_space()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._rngs: list[np.random.Generator] = [seeding.np_random()[0] for _ in range(self.num_envs)]
        self._last_obs: dict[str, np.ndarray] | None = None

    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None):
        if seed is not None:
            seeds = [seed + i for i in range(self.num_envs)] if isinstance(seed, int) else list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed: {len(seeds)} seeds for {self.num_envs} envs")
            # Each sub-env's stream is the one R2S2RGraspEnv.reset(seed=s) starts: the same episodes.
            self._rngs = [seeding.np_random(s)[0] for s in seeds]
        mask = None if options is None else options.get("reset_mask")
        if mask is not None and self._last_obs is None:
            raise ValueError("reset(options={'reset_mask': ...}) needs a full reset() first")
        idx = list(range(self.num_envs)) if mask is None else [int(i) for i in np.flatnonzero(mask)]
        obs, infos = self._core.reset(idx, self._draw(idx), **_core.reset_options(options))
        if len(idx) < self.num_envs:
            # Sub-envs outside the mask keep their last observation, as in SyncVectorEnv.
            full = {k: v.copy() for k, v in self._last_obs.items()}
            for k, v in obs.items():
                full[k][idx] = v
            obs = full
        self._last_obs = obs
        return obs, self._merge(infos, idx)

    def step(self, actions):
        obs, reward, terminated, truncated, infos = self._core.step(_core.action_rows(actions, self.num_envs))
        done = [int(i) for i in np.flatnonzero(terminated | truncated)]
        if self.metadata["autoreset_mode"] == AutoresetMode.DISABLED:
            self._last_obs = obs
            return obs, reward, terminated, truncated, self._merge(infos, range(self.num_envs))
        running = [i for i in range(self.num_envs) if i not in set(done)]
        info = self._merge([infos[i] for i in running], running)
        if done:
            # As SyncVectorEnv does under SAME_STEP: a finished sub-env reports its reset's
            # observation and info, and the step's under final_obs and final_info.
            new_obs, new_infos = self._core.reset(done, self._draw(done))
            info["final_obs"] = np.full(self.num_envs, None, dtype=object)
            info["final_info"] = np.full(self.num_envs, None, dtype=object)
            for j, i in enumerate(done):
                info["final_obs"][i] = {k: v[i].copy() for k, v in obs.items()}
                info["final_info"][i] = infos[i]
                for k, v in new_obs.items():
                    obs[k][i] = v[j]
            info = self._merge(new_infos, done, info)
        self._last_obs = obs
        return obs, reward, terminated, truncated, info

    def render(self):
        if self.render_mode == "rgb_array":
            return tuple(self._core.render_rgb(i, *self._render_size) for i in range(self.num_envs))
        if self.render_mode == "depth_array":
            return tuple(self._core.render_depth(i) for i in range(self.num_envs))
        return None

    def grasp_to_action(self, pose, width: float) -> np.ndarray:
        """The action of a grasp: ``pose`` a 4x4 matrix (m; z = approach, x = closing), ``width`` m."""
        return _core.grasp_action(self._core, pose, width)

    def close_extras(self, **kwargs):
        _core.close(self._core)

    def _draw(self, idx) -> list[int]:
        return [int(self._rngs[i].integers(0, 2**63)) for i in idx]

    def _merge(self, infos: list[dict], idx, into: dict | None = None) -> dict:
        out = {} if into is None else into
        for info, i in zip(infos, idx, strict=True):
            out = self._add_info(out, info, i)
        return out


# Keeps the two classes' arguments documented and defaulted in one place.
R2S2RGraspVectorEnv.__init__.__doc__ = R2S2RGraspEnv.__doc__
_core.extend_signature(R2S2RGraspVectorEnv.__init__, _KEYWORDS)
