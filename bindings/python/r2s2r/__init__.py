"""r2s2r: geometric Real2Sim2Real grasping.

Stages, each a module mirroring a command-line verb:

- ``r2s2r.objects``: the procedural object set (bottles, bowls, cans, mugs).
- ``r2s2r.scenes``: tabletop scenes: sample, rearrange, load.
- ``r2s2r.sensing``: posed depth cameras with noise, instance masks, pictures.
- ``r2s2r.sim``: grasp trials in rapier with URDF grippers and planner noise.
- ``r2s2r.label``: grasp candidates labelled by noisy trials, one dataset per scene.

All work happens in the Rust core (``r2s2r._r2s2r``); these modules convert arguments and
results. Errors arrive as ``ValueError`` (a bad argument), ``FileNotFoundError`` or
``r2s2r.R2S2RError``, with a message naming the file, the field and the value.
"""

from r2s2r import label, objects, scenes, sensing, sim
from r2s2r._r2s2r import R2S2RError, __version__

__all__ = ["R2S2RError", "__version__", "label", "objects", "scenes", "sensing", "sim"]
