"""Closed-loop control of the angle of attack: the robot's rotation (plant) and the PID controller."""

from .pid import PIDController, check_stability, closed_loop_poles
from .plant import RotationDynamics

__all__ = ["RotationDynamics", "PIDController", "closed_loop_poles", "check_stability"]
