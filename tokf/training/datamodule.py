"""The Lightning data layer: a generated dataset's splits as batches of expert steps."""

from __future__ import annotations

import logging
from pathlib import Path

import torch
from lightning.pytorch import LightningDataModule
from torch.utils.data import BatchSampler, DataLoader, RandomSampler, SequentialSampler

from tokf.data.dataset import load_split, read_manifest
from tokf.data.steps import ExpertStepStore
from tokf.rollout.evaluate import EvalCase, eval_cases

log = logging.getLogger(__name__)


def _as_is(batch):
    """The store already returns a whole ``Batch`` per index list."""
    return batch


class ImitationDataModule(LightningDataModule):
    """Train/valid/test splits of a dataset folder (made by ``tokf-generate``).

    A batch is ``batch_size`` (case, step) pairs, each a graph of all the case's agents, as
    one PyG ``Batch``. ``train_store`` grows when the online expert adds cases, so the trainer
    reloads the train loader every epoch.
    """

    def __init__(
        self,
        data_dir: str,
        batch_size: int = 64,
        num_workers: int = 0,
        obs_radius: int = 5,
        comm_radius: float = 7.0,
        cost_to_go: bool = False,
        max_train_cases: int | None = None,
        max_valid_cases: int | None = None,
        seed: int = 0,
    ) -> None:
        super().__init__()
        self.data_dir = Path(data_dir)
        self.batch_size, self.num_workers = batch_size, num_workers
        self.obs_radius, self.comm_radius, self.cost_to_go = obs_radius, comm_radius, cost_to_go
        self.max_train_cases, self.max_valid_cases = max_train_cases, max_valid_cases
        self.seed = seed
        self.train_store: ExpertStepStore | None = None

    def setup(self, stage: str | None = None) -> None:
        if self.train_store is not None:
            return
        splits = read_manifest(self.data_dir)["splits"]
        for split in ("train", "valid"):
            if split not in splits:
                raise KeyError(f"{self.data_dir}: no '{split}' split (it has {sorted(splits)})")
        train = load_split(self.data_dir, "train")
        valid = load_split(self.data_dir, "valid")
        if self.max_train_cases:
            train = train.subset(slice(0, self.max_train_cases))
        if self.max_valid_cases:
            valid = valid.subset(slice(0, self.max_valid_cases))
        world = {"cost_to_go": self.cost_to_go}
        self.train_store = ExpertStepStore.from_cases(
            train, self.obs_radius, self.comm_radius, **world
        )
        self.valid_store = ExpertStepStore.from_cases(
            valid, self.obs_radius, self.comm_radius, **world
        )
        self.train_cases: list[EvalCase] = eval_cases(train)
        self.valid_cases: list[EvalCase] = eval_cases(valid)
        log.info(
            "data %s: %d train cases (%d steps), %d valid cases (%d steps)",
            self.data_dir,
            len(train),
            len(self.train_store),
            len(valid),
            len(self.valid_store),
        )

    def _loader(self, store: ExpertStepStore, shuffle: bool) -> DataLoader:
        generator = torch.Generator().manual_seed(
            self.seed + (self.trainer.current_epoch if self.trainer else 0)
        )
        sampler = RandomSampler(store, generator=generator) if shuffle else SequentialSampler(store)
        return DataLoader(
            store,
            sampler=BatchSampler(sampler, self.batch_size, drop_last=False),
            batch_size=None,
            collate_fn=_as_is,
            num_workers=self.num_workers,
            persistent_workers=False,
        )

    def train_dataloader(self) -> DataLoader:
        return self._loader(self.train_store, shuffle=True)

    def val_dataloader(self) -> DataLoader:
        return self._loader(self.valid_store, shuffle=False)
