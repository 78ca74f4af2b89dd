"""What the repository ships carries nothing of the machine that made it: no absolute path in
any file a clone has (the shipped policy files' payloads included), and every model card in the
format :mod:`tokf.training.zoo` writes."""

from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

import pytest
import torch

from tokf.rollout.execution import Execution, preset_names
from tokf.rollout.policy import read_policy_payload
from tokf.training.zoo import CARD_METRICS, run_only

ROOT = Path(__file__).resolve().parents[1]
ZOO = ROOT / "tokf" / "zoo"

# A path into a machine's own folders: a home, the scratch folders, this project's work tree.
# Not preceded by a name character, so a URL's or a relative path's middle does not count.
ABSOLUTE = r"(?<![\w.~-])/(?:work|root|home|tmp|Users|mnt)/"
ABSOLUTE_TEXT = re.compile(ABSOLUTE)
ABSOLUTE_BYTES = re.compile(ABSOLUTE.encode())

CARD_KEYS = {"name", "command", "execution", "run_dir", "config", "training", "history", "test"}
POLICY_KEYS = {"format", "build", "state_dict", "world", "execution"}
# The best model runs, by default, with the execution chosen for it on held-out episodes.
BEST_MODEL = "tokf_sage_k3_ctg_mixed"
BEST_EXECUTION = Execution(
    action_selection="argmax",
    shield="pibt",
    stuck_steps=3,
    stuck_ranking="distance",
    stuck_until_goal=True,
    give_way=True,
    swap=True,
    make_way=True,
)


def repository_files() -> list[Path]:
    """Tracked files and the untracked ones git would add (those about to be committed)."""
    if not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    listed = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT,
        capture_output=True,
        check=True,
    ).stdout.decode()
    return [ROOT / name for name in sorted(set(listed.split("\0"))) if (ROOT / name).is_file()]


def strings(value):
    """Every string inside a payload of containers (keys too); tensors hold none."""
    if isinstance(value, str):
        yield value
    elif isinstance(value, dict):
        for key, item in value.items():
            yield from strings(key)
            yield from strings(item)
    elif isinstance(value, list | tuple):
        for item in value:
            yield from strings(item)


def test_no_absolute_path_in_the_repository():
    found = []
    for path in repository_files():
        name = path.relative_to(ROOT).as_posix()
        if path.suffix == ".pt":  # a zip of pickles: read what it holds, not its bytes
            payload = torch.load(path, map_location="cpu", weights_only=True)
            found += [f"{name}: {s!r}" for s in strings(payload) if ABSOLUTE_TEXT.search(s)]
            continue
        data = path.read_bytes()
        for match in ABSOLUTE_BYTES.finditer(data):
            line = data.count(b"\n", 0, match.start()) + 1
            context = data[match.start() : match.start() + 60].split(b"\n")[0]
            found.append(f"{name}:{line}: {context.decode(errors='replace')}")
    assert not found, "absolute paths:\n" + "\n".join(found)


def card_files() -> list[Path]:
    return sorted(ZOO.glob("*.json"))


def test_every_shipped_model_has_a_card():
    assert card_files()
    assert [p.stem for p in card_files()] == sorted(p.stem for p in ZOO.glob("*.pt"))


def occurrences(tree, subtree) -> int:
    """How many times ``subtree`` appears inside ``tree`` (itself included)."""
    count = int(tree == subtree)
    if isinstance(tree, dict):
        count += sum(occurrences(value, subtree) for value in tree.values())
    return count


@pytest.mark.parametrize("card_file", card_files(), ids=lambda p: p.stem)
def test_card_format(card_file):
    card = json.loads(card_file.read_text())
    assert set(card) == CARD_KEYS
    assert card["name"] == card_file.stem
    words = card["command"].split()
    assert words[0] == "tokf-train" and not [w for w in words[1:] if run_only(w)]
    # the execution in full, the one the shipped file carries
    assert Execution.from_dict(card["execution"]).to_dict() == card["execution"]
    payload = read_policy_payload(ZOO / f"{card['name']}.pt")
    assert set(payload) <= POLICY_KEYS
    assert Execution.from_dict(payload.get("execution")).to_dict() == card["execution"]
    # the config once: the model's settings in one place, the others interpolating them
    config = card["config"]
    assert occurrences(config, config["model"]) == 1
    assert config["module"]["model"] == "${model}"
    # the run's own files relative to its folder
    checkpoint = Path(card["training"]["best_checkpoint"])
    assert not checkpoint.is_absolute() and ".." not in checkpoint.parts
    assert not Path(card["run_dir"]).is_absolute()
    assert card["history"] and all("epoch" in row for row in card["history"])
    test = card["test"]
    assert set(test) == {"instances", "execution", *CARD_METRICS}
    assert Execution.from_dict(test["execution"]).to_dict() == test["execution"]


def test_the_best_model_carries_its_best_execution():
    payload = read_policy_payload(ZOO / f"{BEST_MODEL}.pt")
    assert Execution.from_dict(payload["execution"]) == BEST_EXECUTION
    assert [name for name in preset_names() if Execution().override(name) == BEST_EXECUTION]


def test_the_readme_stays_a_short_guide():
    # the details live in docs/ (execution.md, extending.md, results/): the README links them
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= 350, f"README.md has {len(lines)} lines; move details to docs/"
