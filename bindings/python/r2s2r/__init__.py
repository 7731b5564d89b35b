"""r2s2r: geometric Real2Sim2Real grasping.

Stages, each a module mirroring a command-line verb:

- ``r2s2r.objects``: the procedural object set (bottles, bowls, cans, mugs).
- ``r2s2r.scenes``: tabletop scenes: sample, rearrange, load.
- ``r2s2r.sensing``: posed depth cameras with noise, instance masks, pictures.
- ``r2s2r.sim``: grasp trials in rapier with URDF grippers and planner noise.
- ``r2s2r.grippers``: plug in a new gripper: import a URDF, draw it, check it.
- ``r2s2r.label``: grasp candidates labelled by noisy trials, one dataset per scene.
- ``r2s2r.envs``: the Gymnasium envs; ``import r2s2r`` registers ``R2S2RGrasp`` (one grasp
  per episode) and ``R2S2RClutterRemoval`` (VGN/GIGA's clutter-removal protocol).
- ``r2s2r.reconstruct``: replicas of observed scenes (ConvONet + MISE and the baselines).

All work happens in the Rust core (``r2s2r._r2s2r``); these modules convert arguments and
results. The core's configuration types (``ObserveParams``, ``CameraRig``, ``NoiseModel``,
``GraspConfig``, ``LabelConfig``, ``RetrievalSource``) and ``Gripper`` are classes with the
core's defaults; keyword arguments replace fields, and they pickle.
Errors arrive as ``ValueError`` (a bad argument), ``FileNotFoundError`` or
``r2s2r.R2S2RError``, with a message naming the file, the field and the value.
"""

import gymnasium as _gym

from r2s2r import grippers, label, objects, reconstruct, scenes, sensing, shipped, sim
from r2s2r._r2s2r import (
    LABEL_THRESHOLD,
    TABLE_ID,
    CameraRig,
    GraspConfig,
    Gripper,
    LabelConfig,
    NoiseModel,
    ObserveParams,
    R2S2RError,
    RetrievalSource,
    __version__,
)

# Unversioned ids, so that gym.make("R2S2RGrasp") works as written and without a warning; the
# protocol's version is in the env's metadata and info. A second import (importlib.reload)
# must not register twice, which warns.
for _id, _kwargs in (("R2S2RGrasp", {}), ("R2S2RClutterRemoval", {"clutter": True})):
    if _id not in _gym.registry:
        _gym.register(
            _id,
            entry_point="r2s2r.envs:R2S2RGraspEnv",
            vector_entry_point="r2s2r.envs:R2S2RGraspVectorEnv",
            kwargs=_kwargs,
        )

__all__ = [
    "LABEL_THRESHOLD",
    "TABLE_ID",
    "CameraRig",
    "GraspConfig",
    "Gripper",
    "LabelConfig",
    "NoiseModel",
    "ObserveParams",
    "R2S2RError",
    "RetrievalSource",
    "__version__",
    "grippers",
    "label",
    "objects",
    "reconstruct",
    "scenes",
    "sensing",
    "shipped",
    "sim",
]
