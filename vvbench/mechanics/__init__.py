"""Multibody blocks (SDTlib): kinematic models, DCMs, rotations as LFTs, rigid and flexible bodies."""

from .bodies import FlexibleAppendage, mode_lft, rigid_body_lft
from .kinematics import dcm6, rigid_mass, skew, tau
from .rotation import axis_rotation, half_rotation_lft, rotation6_lft, rotation_lft, rx

__all__ = [
    "FlexibleAppendage",
    "axis_rotation",
    "dcm6",
    "half_rotation_lft",
    "mode_lft",
    "rigid_body_lft",
    "rigid_mass",
    "rotation6_lft",
    "rotation_lft",
    "rx",
    "skew",
    "tau",
]
