"""Offline torch tool: differentiable simulator, system identification, primitive library."""
