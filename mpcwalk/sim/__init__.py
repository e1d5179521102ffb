"""Simulation stage: the closed loop in MuJoCo, pushes, and the push-recovery study."""
