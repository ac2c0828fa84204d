"""docs/architecture.md's "where to change what" is true: every file it names exists and every name it gives
(a table, a function, a record) is defined in one of the files of its row."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "architecture.md"


def _rows(text: str) -> list[str]:
    section = text.split("### Where to change what", 1)[1]
    return [ln for ln in section.splitlines() if ln.startswith("| ") and not ln.startswith("| to change")]


def _check_row(row: str) -> list[str]:
    """What the row names that does not exist (files) or is not defined in its files (names)."""
    tokens = re.findall(r"`([^`]+)`", row.split("|")[2])
    paths = [t.split(":")[0] for t in tokens if "/" in t]
    errors = [f"missing file {p}" for p in paths if not (ROOT / p).exists()]
    sources = "\n".join((ROOT / p).read_text(encoding="utf-8") for p in paths if (ROOT / p).is_file())
    names = [t.split(":")[1] for t in tokens if ":" in t] + [t for t in tokens if "/" not in t]
    for name in names:
        if not re.search(rf"\b{re.escape(name)}\b", sources):
            errors.append(f"{name} not found in {paths}")
    return errors


def test_every_row_names_files_that_exist_and_names_they_define() -> None:
    rows = _rows(DOC.read_text(encoding="utf-8"))
    assert len(rows) >= 10
    errors = [f"{r.split('|')[1].strip()}: {e}" for r in rows for e in _check_row(r)]
    assert not errors, "\n".join(errors)


def test_the_check_fails_on_a_wrong_row() -> None:
    assert _check_row("| x | `drill_env/envs/nope.py` |")
    assert _check_row("| x | `drill_env/envs/rewards.py` (`reward_termz`) |") == [
        "reward_termz not found in ['drill_env/envs/rewards.py']"
    ]
    assert _check_row("| x | `drill_env/envs/rewards.py` (`reward_terms`, `REWARD_TABLE`) |") == []
