"""Offline torch tool: differentiable simulator, system identification, primitive library."""

__version__ = "0.1.0"
