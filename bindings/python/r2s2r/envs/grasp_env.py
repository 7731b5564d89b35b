"""``R2S2RGrasp`` and ``R2S2RClutterRemoval``: Gymnasium envs over the Rust grasp simulator."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from r2s2r.envs import _core

# The core's defaults, read once: every default of the signature below comes from Rust.
_D = _core.DEFAULTS

#: Version of the benchmark protocol (success rule, action and observation meaning).
PROTOCOL_VERSION = 1


class R2S2RGraspEnv(_core.PickleByReplay, gym.Env):
    """One grasp attempt in one tabletop scene, executed by a floating parallel-jaw gripper in
    rapier (plan, approach, close with force-limited fingers, lift 10 cm, judge).

    ## Description
    ``reset`` draws a scene from the scene set (seeded), builds its variant (original, or its
    objects rearranged), chooses the target and observes it with posed depth cameras.
    ``step(action)`` executes the grasp and ends the episode. With ``clutter=True``
    (``R2S2RClutterRemoval``) a successful grasp removes its object and attempts continue.

    ## Action Space
    ``Box(-1, 1, (8,), float32)``:

    | Num | Action | Mapping |
    |---|---|---|
    | 0-2 | TCP position x, y, z | linear onto the workspace: -1 = min, +1 = max |
    | 3-6 | quaternion qx, qy, qz, qw (scalar last) | normalized; norm < 1e-6 means top-down |
    | 7 | opening width | linear onto [0, the gripper's max width] |

    The default workspace runs from {workspace_min} to {workspace_max} m; top-down
    is the approach along -z with closing along x.

    The grasp frame is the design's: origin at the TCP between the fingertips, z the approach
    direction, x the closing direction. Components outside [-1, 1] are clipped. NaN or
    infinite components raise ``ValueError`` naming the component. ``env.unwrapped.grasp_to_action``
    turns a 4x4 grasp pose and a width into an action.

    ## Observation Space
    A ``Dict``, by ``obs_mode``; ids are 0 background, 65535 table, object index + 1 (stable
    while clutter removal takes objects away):

    | obs_mode | Key | Shape | dtype | Min | Max |
    |---|---|---|---|---|---|
    | depth | depth (z-depth, m, 0 = no measurement) | (views, H, W) | float32 | 0 | 100 |
    | depth | segmentation | (views, H, W) | uint16 | 0 | 65535 |
    | depth | intrinsics (K) | (views, 3, 3) | float32 | -1e6 | 1e6 |
    | depth | extrinsics (camera to world, OpenCV axes) | (views, 4, 4) | float32 | -1e6 | 1e6 |
    | pointcloud | points (world frame, inside the workspace) | (points, 3) | float32 | workspace min | workspace max |
    | pointcloud | segmentation | (points,) | uint16 | 0 | 65535 |
    | tsdf | tsdf (VGN's grid: 0.5 at the surface, 0 unobserved) | (r, r, r) | float32 | 0 | 1 |
    | tsdf | segmentation (majority id of the voxel's points) | (r, r, r) | uint16 | 0 | 65535 |
    | all | target (its instance id; 0 under ``target="any"``) | (1,) | int32 | 0 | most objects in a scene |

    Defaults: {num_cameras} cameras on a {cameras} (radius {camera_radius} m, height {camera_height} m)
    at {image_size[0]} x {image_size[1]} pixels, noise {noise!r}. That is ``r2s2r observe``'s camera at
    half resolution and half the views: a quarter of the rays per view, and between them the
    three see every object of the shipped scenes.

    ## Rewards
    1.0 when the grasp succeeds (the judged object is held above 10 cm after the lift and no
    neighbour tilted more than 15 degrees or moved more than 2 cm), else 0.0.

    ## Starting State
    A scene drawn uniformly from the split with ``self.np_random``; the episode seed in
    ``info["episode_seed"]`` replays it. ``options`` may fix ``scene_index`` or ``scene_id``,
    ``variant`` and ``target``.

    ## Episode End
    1. Termination: the grasp was executed (``R2S2RGrasp``; every episode is one step).
    2. Termination (clutter removal): the scene is cleared, or no remaining object is visible.
    3. Truncation (clutter removal): ``max_failures`` failed attempts in a row (VGN's 2), or
       ``max_attempts`` attempts (0 = twice the objects).

    A single-grasp episode's final observation repeats the reset's (nothing is rendered again).

    ## Info
    ``is_success``, ``failure_reason`` (None, ``collision_on_approach``, ``planning_failure``,
    ``empty``, ``slip``, ``neighbour_disturbed``), ``grasped_object_id`` (instance id, 0 = none),
    ``judged_object_id``, ``neighbours_disturbed``, ``scene_id``, ``scene_index``, ``split``,
    ``variant``, ``episode_seed``, ``target_id``, ``objects_left``, ``attempts``,
    ``protocol_version`` and the trial's measurements (``grasp_width``, ``target_height``, ...).

    ## Arguments
    | Parameter | Type | Default | Description |
    |---|---|---|---|
    | scenes | str | {scenes!r} | a scene directory, or the shipped set |
    | split | str | {split!r} | ``dir/split/``, else the scenes named ``split_*``; "all" keeps every scene |
    | variant | str | {variant!r} | "original" or "rearranged" (same objects, new poses seeded per episode) |
    | replica | str or None | None | a directory of replicas; see below |
    | gripper | str | {gripper!r} | panda, xarm, robotiq_2f85, or a folder with a URDF and manifest.json |
    | obs_mode | str | {obs_mode!r} | "depth", "pointcloud" or "tsdf" |
    | cameras | str | {cameras!r} | "ring", "hemisphere" or "side" (GIGA's single view) |
    | num_cameras | int | {num_cameras} | cameras on the rig (the side view has one) |
    | camera_radius, camera_height | float, float | {camera_radius}, {camera_height} | the rig's placement, m |
    | image_size | (int, int) | {image_size} | width, height; 57.8 degree horizontal field of view |
    | noise | str | {noise!r} | "none", "kinect" (SimKinect, the paper's) or "gamma" (GIGA) |
    | noise_level | float | {noise_level} | noise strength: 0 = none, 1 = the reference model |
    | planner_noise | float | {planner_noise} | scale of the planner's tracking noise; 0 = deterministic trials |
    | target | str | {target!r} | "any" (the object nearest the TCP), "random" or "nearest_centre" |
    | points | int | {points} | point-cloud size |
    | tsdf_resolution | int | {tsdf_resolution} | TSDF voxels per edge over the workspace |
    | workspace | 6 floats | see above | min xyz, max xyz, m |
    | grasp_config | dict | None (no changes) | ``GraspConfig`` fields (``lift_height``, ``shake_cycles``, ...) |
    | clutter | bool | {clutter} | run the clutter-removal protocol (``R2S2RClutterRemoval``) |
    | max_attempts | int | {max_attempts} | attempts per round; 0 = twice the objects |
    | max_failures | int | {max_failures} | failed attempts in a row that end a round |
    | render_mode | str | None | "rgb_array" or "depth_array" |
    | render_size | (int, int) | {render_size} | size of each rgb_array view |
    | server | str or None | None | ``HOST:PORT`` of an ``r2s2r serve``: the episodes run there |
    | server_token | str or None | None | the server's bearer token (default ``$R2S2R_SERVER_TOKEN``) |
    | server_ca | str or None | None | a PEM root certificate: connect with TLS |

    ``rgb_array`` renders the scene from an oblique camera and from above, side by side: uint8
    (h, 2w, 3). ``depth_array`` is the first camera's depth in the last observation, (H, W).

    A replica (``replica=DIR``) is a scene whose ``source.scene`` names a scene of the set, with
    the same number of objects: grasps run in the replica while the cameras observe the scene,
    which is how training data is collected on a reconstruction. Original variant only.

    >>> import gymnasium as gym, r2s2r
    >>> env = gym.make("R2S2RGrasp", obs_mode="tsdf")
    >>> obs, info = env.reset(seed=0)
    >>> obs["tsdf"].shape
    (40, 40, 40)

    ## Version History
    ## Pickling
    ``pickle`` and ``copy.deepcopy`` work, mid-episode too: the copy is rebuilt from the keyword
    arguments, takes over ``np_random`` and replays the current episode (its reset, and for
    clutter removal the attempts so far), so it continues with the same steps and episodes.
    The replay repeats those grasps: a copy costs as much time as they took.

    ## Version History
    * protocol 1: first version.
    """

    metadata = {"render_modes": ["rgb_array", "depth_array"], "render_fps": 4, "protocol_version": PROTOCOL_VERSION}

    def __init__(
        self,
        *,
        scenes: str | os.PathLike = _D["scenes"],
        split: str = _D["split"],
        variant: str = _D["variant"],
        replica: str | os.PathLike | None = None,
        gripper: str | os.PathLike = _D["gripper"],
        obs_mode: str = _D["obs_mode"],
        cameras: str = _D["cameras"],
        num_cameras: int = _D["num_cameras"],
        camera_radius: float = _D["camera_radius"],
        camera_height: float = _D["camera_height"],
        image_size: tuple[int, int] = _D["image_size"],
        noise: str = _D["noise"],
        noise_level: float = _D["noise_level"],
        planner_noise: float = _D["planner_noise"],
        target: str = _D["target"],
        points: int = _D["points"],
        tsdf_resolution: int = _D["tsdf_resolution"],
        workspace: Sequence[float] | None = _D["workspace"],
        grasp_config: Mapping[str, Any] | None = None,
        clutter: bool = _D["clutter"],
        max_attempts: int = _D["max_attempts"],
        max_failures: int = _D["max_failures"],
        render_mode: str | None = None,
        render_size: tuple[int, int] = _D["render_size"],
        server: str | None = None,
        server_token: str | None = None,
        server_ca: str | os.PathLike | None = None,
    ):
        _core.check_render_mode(render_mode, self.metadata["render_modes"])
        self.render_mode = render_mode
        self._render_size = tuple(int(v) for v in render_size)
        # What rebuilds the core on unpickling; the rest of the state pickles as it is.
        self._kwargs = _core.core_arguments(locals())
        self._core = _core.build(1, **self._kwargs)
        self._spec = self._core.spec()
        self.observation_space = _core.observation_space(self._spec)
        self.action_space = _core.action_space()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        episode_seed = int(self.np_random.integers(0, 2**63))
        obs, infos = self._core.reset([0], [episode_seed], **_core.reset_options(options))
        return {k: v[0] for k, v in obs.items()}, infos[0]

    def step(self, action):
        obs, reward, terminated, truncated, infos = self._core.step(_core.action_rows(action, 1))
        return {k: v[0] for k, v in obs.items()}, float(reward[0]), bool(terminated[0]), bool(truncated[0]), infos[0]

    def render(self):
        if self.render_mode == "rgb_array":
            return self._core.render_rgb(0, *self._render_size)
        if self.render_mode == "depth_array":
            return self._core.render_depth(0)
        return None

    def grasp_to_action(self, pose, width: float) -> np.ndarray:
        """The action of a grasp: ``pose`` a 4x4 matrix (m; z = approach, x = closing), ``width`` m."""
        return _core.grasp_action(self._core, pose, width)

    def close(self):
        _core.close(self._core)


# The documented defaults are the core's too (python -OO strips docstrings).
if R2S2RGraspEnv.__doc__:
    R2S2RGraspEnv.__doc__ = R2S2RGraspEnv.__doc__.format_map(
        {**_D, "workspace_min": tuple(_D["workspace"][:3]), "workspace_max": tuple(_D["workspace"][3:])}
    )
