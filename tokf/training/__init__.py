"""The Lightning layer: a data module over a dataset, imitation training, its callbacks."""
