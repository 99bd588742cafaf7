"""Identification: measured joint torques -> the robot's base parameters (OLS, WLS, with standard
errors and the condition number), its physically consistent standard parameters (an SDP), and
excitation trajectories designed for it (docs/identification.md).  Above sim, below scenario."""
from rrarm.identify.data import DataError, Measurements, read_measurements
from rrarm.identify.estimate import Identification, identify

__all__ = ["DataError", "Identification", "Measurements", "identify", "read_measurements"]
