"""Datasets: generation (shards, manifest), reading cases and expert steps, MovingAI export.

Generation and reading are NumPy only; :mod:`tokf.data.steps` wraps the steps as tensors.
"""
