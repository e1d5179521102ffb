"""mpcwalk: humanoid walking pattern generation by preview control and constrained QP."""

__version__ = "0.1.0"
