"""VGN (Breyer et al., CoRL 2020) with the paper's all-voxel negatives, trained on r2s2r label files.

``model`` holds the network, ``dataset`` turns label files into densely annotated object grids,
``loss`` is VGN's loss with the ``negatives`` switch, ``train`` fits the network, ``inference``
turns grids or a depth observation into ranked grasps in the r2s2r grasp frame.
"""

from r2s2r_agents.vgn.dataset import (
    VGNDataset,
    annotate,
    quaternion_to_rotation,
    read_label_file,
    rotation_to_quaternion,
)
from r2s2r_agents.vgn.inference import load, predict, predict_observation
from r2s2r_agents.vgn.loss import rotation_loss, vgn_loss
from r2s2r_agents.vgn.model import VGN, VGNConfig
from r2s2r_agents.vgn.train import TrainArgs, train

__all__ = [
    "VGN",
    "TrainArgs",
    "VGNConfig",
    "VGNDataset",
    "annotate",
    "load",
    "predict",
    "predict_observation",
    "quaternion_to_rotation",
    "read_label_file",
    "rotation_loss",
    "rotation_to_quaternion",
    "train",
    "vgn_loss",
]
