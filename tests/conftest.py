"""Shared fixtures: a small generated dataset."""

from __future__ import annotations

from pathlib import Path

import pytest
from support import data_config


@pytest.fixture(scope="session")
def smoke_dataset(tmp_path_factory) -> Path:
    """``data=smoke`` generated once for the whole session (read-only for the tests)."""
    from tokf.data.generate import generate_dataset
    from tokf.data.spec import DatasetSpec

    out = tmp_path_factory.mktemp("smoke")
    generate_dataset(DatasetSpec.from_dict(data_config("smoke")), out, num_workers=1,
                     progress=False)
    return out
