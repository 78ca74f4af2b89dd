"""The Lightning model layer: imitation of the expert's actions by a :class:`Policy`."""

from __future__ import annotations

import torch
import torch.nn.functional as F  # noqa: N812 - the conventional name
from lightning.pytorch import LightningModule

from tokf.models.policy import build_policy
from tokf.rollout.execution import Execution
from tokf.rollout.policy import POLICY_FORMAT


class ImitationModule(LightningModule):
    """Cross-entropy on the expert's action of every agent at every step (the mean over the
    policy's communication rounds, so that a first round's tentative move is one too).

    ``model`` holds the keyword arguments of :func:`tokf.models.policy.build_policy`, so a
    checkpoint rebuilds its policy with no code beyond tokf's. Every checkpoint also carries a
    ``tokf_policy`` entry (plain types and tensors) that :func:`tokf.load_policy` reads without
    importing Lightning. ``execution`` (:class:`tokf.rollout.execution.Execution`'s fields) is
    how the policy will be deployed: validation and the online expert roll out with it, and
    the policy file carries it as its default.
    """

    def __init__(
        self,
        model: dict,
        lr: float = 1e-3,
        weight_decay: float = 1e-5,
        max_epochs: int = 100,
        obs_radius: int = 5,
        comm_radius: float = 7.0,
        channels_last: bool = True,
        execution: dict | None = None,
    ) -> None:
        super().__init__()
        self.save_hyperparameters()
        self.policy = build_policy(**model)
        self.cost_to_go = bool(model.get("cost_to_go", False))
        if channels_last:  # same numbers, a faster layout for CPU convolutions
            self.policy.encoder.use_channels_last()

    def forward(self, batch) -> torch.Tensor:
        return self.policy(batch)

    def _step(self, batch, stage: str) -> torch.Tensor:
        rounds = self.policy.round_logits(batch)
        logits = rounds[-1]
        loss = torch.stack([F.cross_entropy(scores, batch.y) for scores in rounds]).mean()
        accuracy = (logits.argmax(-1) == batch.y).float().mean()
        size = batch.num_graphs
        self.log(
            f"{stage}/loss",
            loss,
            batch_size=size,
            prog_bar=stage == "train",
            on_step=False,
            on_epoch=True,
        )
        self.log(
            f"{stage}/accuracy",
            accuracy,
            batch_size=size,
            prog_bar=True,
            on_step=False,
            on_epoch=True,
        )
        return loss

    def training_step(self, batch, batch_index: int) -> torch.Tensor:
        return self._step(batch, "train")

    def validation_step(self, batch, batch_index: int) -> None:
        self._step(batch, "val")

    def on_train_epoch_end(self) -> None:
        for name, value in self.policy.thetas().items():
            self.log(f"theta/{name}", value)

    def configure_optimizers(self):
        optimizer = torch.optim.Adam(
            self.parameters(), lr=self.hparams.lr, weight_decay=self.hparams.weight_decay
        )
        schedule = torch.optim.lr_scheduler.CosineAnnealingLR(
            optimizer, T_max=self.hparams.max_epochs
        )
        return {"optimizer": optimizer, "lr_scheduler": schedule}

    def policy_payload(self) -> dict:
        """What :func:`tokf.load_policy` needs: build arguments, weights, world settings."""
        return {
            "format": POLICY_FORMAT,
            "build": dict(self.hparams.model),
            "state_dict": {k: v.detach().cpu() for k, v in self.policy.state_dict().items()},
            "execution": Execution.from_dict(self.hparams.execution).to_dict(),
            "world": {
                "obs_radius": self.hparams.obs_radius,
                "comm_radius": self.hparams.comm_radius,
                "cost_to_go": self.cost_to_go,
            },
        }

    def on_save_checkpoint(self, checkpoint: dict) -> None:
        checkpoint["tokf_policy"] = self.policy_payload()
