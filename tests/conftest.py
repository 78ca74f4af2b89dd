"""Shared fixtures: the repo's paths and a small generated dataset."""

from __future__ import annotations

from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

REPO = Path(__file__).resolve().parents[1]
SHARED_MAPS = REPO.parent / "shared" / "maps"


def data_config(name: str, overrides: list[str] | None = None) -> dict:
    """The ``data`` node of ``conf/generate.yaml`` composed with ``data=<name>``."""
    with initialize_config_dir(config_dir=str(REPO / "conf"), version_base="1.3"):
        cfg = compose("generate", overrides=[f"data={name}", *(overrides or [])])
    return OmegaConf.to_container(cfg.data, resolve=True)


@pytest.fixture(scope="session")
def smoke_dataset(tmp_path_factory) -> Path:
    """``data=smoke`` generated once for the whole session (read-only for the tests)."""
    from tokf.data.generate import generate_dataset
    from tokf.data.spec import DatasetSpec

    out = tmp_path_factory.mktemp("smoke")
    generate_dataset(
        DatasetSpec.from_dict(data_config("smoke")), out, num_workers=1, progress=False
    )
    return out
