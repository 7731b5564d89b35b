"""r2s2r: geometric Real2Sim2Real grasping.

Stages, each a module mirroring a command-line verb:

- ``r2s2r.objects``: the procedural object set (bottles, bowls, cans, mugs).
- ``r2s2r.scenes``: tabletop scenes: sample, rearrange, load.
- ``r2s2r.sensing``: posed depth cameras with noise, instance masks, pictures.
- ``r2s2r.reconstruct``: replicas of observed scenes (ConvONet + MISE and the baselines).

All work happens in the Rust core (``r2s2r._r2s2r``); these modules convert arguments and
results. Errors arrive as ``ValueError`` (a bad argument), ``FileNotFoundError`` or
``r2s2r.R2S2RError``, with a message naming the file, the field and the value.
"""

from r2s2r import objects, reconstruct, scenes, sensing
from r2s2r._r2s2r import R2S2RError, __version__

__all__ = ["R2S2RError", "__version__", "objects", "reconstruct", "scenes", "sensing"]
