"""Contact-GraspNet (Sundermeyer et al., ICRA 2021) in plain torch, sized for CPU.

``model`` holds the PointNet++ MSG network, ``dataset`` the per-point targets of a label file,
``loss`` the paper's losses, ``train`` the training loop and ``inference`` the grasps in the
r2s2r grasp frame.
"""

from r2s2r_agents.cgn.dataset import SceneTargets, load_targets
from r2s2r_agents.cgn.inference import load, predict, predict_observation
from r2s2r_agents.cgn.loss import LossConfig, cgn_loss
from r2s2r_agents.cgn.model import CGNConfig, ContactGraspNet
from r2s2r_agents.cgn.train import TrainArgs, train

__all__ = [
    "CGNConfig",
    "ContactGraspNet",
    "LossConfig",
    "SceneTargets",
    "TrainArgs",
    "cgn_loss",
    "load",
    "load_targets",
    "predict",
    "predict_observation",
    "train",
]
