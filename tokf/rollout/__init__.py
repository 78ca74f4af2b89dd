"""Decentralized rollout, evaluation metrics, and the policies they run (``load_policy``).

Needs numpy, torch and torch_geometric only: no Lightning, Hydra or W&B.
"""
