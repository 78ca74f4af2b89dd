"""The Lightning data layer: a generated dataset's splits as batches of expert steps."""

from __future__ import annotations

import logging
from pathlib import Path

import torch
from lightning.pytorch import LightningDataModule
from torch.utils.data import BatchSampler, DataLoader, RandomSampler, SequentialSampler

from tokf.data.dataset import load_split, read_manifest
from tokf.data.steps import ExpertStepStore, MixedStepStore, TeamSizeBatchSampler
from tokf.rollout.evaluate import EvalCase, eval_cases

log = logging.getLogger(__name__)


def _as_is(batch):
    """The store already returns a whole ``Batch`` per index list."""
    return batch


def _interleaved(lists: list[list]) -> list:
    """Round-robin over the lists (the first of each, then the second of each, ...)."""
    longest = max((len(items) for items in lists), default=0)
    return [items[i] for i in range(longest) for items in lists if i < len(items)]


class ImitationDataModule(LightningDataModule):
    """Train/valid/test splits of a dataset folder (made by ``tokf-generate``).

    A batch is ``batch_size`` (case, step) pairs, each a graph of all the case's agents, as
    one PyG ``Batch``. ``train_store`` grows when the online expert adds cases, so the trainer
    reloads the train loader every epoch.

    ``train_splits`` / ``valid_splits`` name the splits to train and validate on (default
    ``train`` / ``valid``; ``<dataset>/<split>`` takes a split of another dataset in the same
    parent folder, e.g. ``mazes/train_016`` beside ``mixed``). Several, with different team
    sizes, make a mixed training set: each batch holds one size's steps
    (:class:`tokf.data.steps.MixedStepStore`), and the cases of the splits are interleaved,
    so that validation's and the online expert's first ``k`` cases cover every split.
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
        train_splits: list[str] | None = None,
        valid_splits: list[str] | None = None,
    ) -> None:
        super().__init__()
        self.train_splits = list(train_splits or ["train"])
        self.valid_splits = list(valid_splits or ["valid"])
        self.data_dir = Path(data_dir)
        self.batch_size, self.num_workers = batch_size, num_workers
        self.obs_radius, self.comm_radius, self.cost_to_go = obs_radius, comm_radius, cost_to_go
        self.max_train_cases, self.max_valid_cases = max_train_cases, max_valid_cases
        self.seed = seed
        self.train_store: ExpertStepStore | MixedStepStore | None = None

    def setup(self, stage: str | None = None) -> None:
        if self.train_store is not None:
            return
        for name in self.train_splits + self.valid_splits:
            folder, split = self._where(name)
            splits = read_manifest(folder)["splits"]
            if split not in splits:
                raise KeyError(f"{folder}: no '{split}' split (it has {sorted(splits)})")
        train = self._load(self.train_splits, self.max_train_cases)
        valid = self._load(self.valid_splits, self.max_valid_cases)
        world = {"cost_to_go": self.cost_to_go}
        if len(train) == 1 and len(valid) == 1:  # one team size: the plain store
            self.train_store = ExpertStepStore.from_cases(
                train[0], self.obs_radius, self.comm_radius, **world
            )
            self.valid_store = ExpertStepStore.from_cases(
                valid[0], self.obs_radius, self.comm_radius, **world
            )
        else:
            self.train_store = MixedStepStore.from_cases(
                train, self.obs_radius, self.comm_radius, **world
            )
            self.valid_store = MixedStepStore.from_cases(
                valid, self.obs_radius, self.comm_radius, **world
            )
        self.train_cases: list[EvalCase] = _interleaved([eval_cases(c) for c in train])
        self.valid_cases: list[EvalCase] = _interleaved([eval_cases(c) for c in valid])
        log.info(
            "data %s: %d train cases (%d steps), %d valid cases (%d steps), splits %s / %s",
            self.data_dir,
            len(self.train_cases),
            len(self.train_store),
            len(self.valid_cases),
            len(self.valid_store),
            ",".join(self.train_splits),
            ",".join(self.valid_splits),
        )

    def _where(self, name: str) -> tuple[Path, str]:
        """A split of this dataset (``train_040``) or of another one beside it
        (``mazes/train_016``: ``<data_dir>/../mazes``), so that datasets combine unchanged."""
        if "/" in name:
            dataset, split = name.rsplit("/", 1)
            return self.data_dir.parent / dataset, split
        return self.data_dir, name

    def _load(self, names: list[str], max_cases: int | None) -> list:
        """The named splits, each cut to ``max_cases``."""
        case_sets = [load_split(*self._where(name)) for name in names]
        if max_cases:
            case_sets = [cases.subset(slice(0, max_cases)) for cases in case_sets]
        return case_sets

    def _loader(self, store: ExpertStepStore | MixedStepStore, shuffle: bool) -> DataLoader:
        generator = torch.Generator().manual_seed(
            self.seed + (self.trainer.current_epoch if self.trainer else 0)
        )
        if isinstance(store, MixedStepStore):
            # one team size per batch; validation's order does not matter for its loss
            batches = TeamSizeBatchSampler(store.sizes(), self.batch_size, generator)
        else:
            order = SequentialSampler(store)
            if shuffle:
                order = RandomSampler(store, generator=generator)
            batches = BatchSampler(order, self.batch_size, drop_last=False)
        return DataLoader(
            store,
            sampler=batches,
            batch_size=None,
            collate_fn=_as_is,
            num_workers=self.num_workers,
            persistent_workers=False,
        )

    def train_dataloader(self) -> DataLoader:
        return self._loader(self.train_store, shuffle=True)

    def val_dataloader(self) -> DataLoader:
        return self._loader(self.valid_store, shuffle=False)
