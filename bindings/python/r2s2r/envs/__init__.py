"""Gymnasium envs over the Rust grasp simulator: ``R2S2RGrasp`` (one grasp per episode) and
``R2S2RClutterRemoval`` (VGN/GIGA's protocol), registered by ``import r2s2r``."""

from r2s2r.envs.grasp_env import PROTOCOL_VERSION, R2S2RGraspEnv
from r2s2r.envs.vector_env import R2S2RGraspVectorEnv

__all__ = ["PROTOCOL_VERSION", "R2S2RGraspEnv", "R2S2RGraspVectorEnv"]
