"""Published numbers cannot drift: every results / value / generated marker of README.md and docs/ renders to what
the Markdown holds now (a table that no longer matches its JSON, or the code's field tables, fails here), every
result file names its command and method, and timings carry machine and date."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import drill_env.docgen  # noqa: F401  (registers the generated tables, as python -m drill_env.published does)
from drill_env import published
from drill_env.published import METHODS, markdown_files, record, render_text, table

ROOT = Path(__file__).resolve().parents[1]


def test_every_markdown_file_is_rendered_from_its_results():
    stale = published.render_files(markdown_files(ROOT), check=True)
    assert not stale, f"stale tables in {stale}: run `python -m drill_env.published`"


def test_every_result_file_has_provenance():
    files = sorted((ROOT / "docs" / "results").glob("*.json"))
    assert files
    for f in files:
        d = json.loads(f.read_text(encoding="utf-8"))
        assert d["schema"] == published.SCHEMA and d["name"] == f.stem, f
        assert d["method"] in METHODS and d["command"], f
        if d["method"] != "deterministic":
            assert d["machine"].get("cpu") and d["machine"].get("cores") and d["date"], f


def test_every_result_file_is_shown_somewhere():
    text = "\n".join(p.read_text(encoding="utf-8") for p in markdown_files(ROOT))
    for f in sorted((ROOT / "docs" / "results").glob("*.json")):
        assert f"results: {f.stem} " in text or f"value: {f.stem} " in text, f"{f.name} is published nowhere"


def test_render_fills_tables_values_and_refuses_unknown_keys(tmp_path):
    record(
        tmp_path / "demo.json", name="demo", command="x --results demo.json", method="cpu",
        values={"rate": 1234.5}, formats={"rate": ",.0f"},
        tables={"t": table(["a", "b"], [["row", -1.25], ["none", None]], [None, ".1f"])},
    )  # fmt: skip
    md = "v <!-- value: demo rate -->?<!-- /value -->\n<!-- results: demo t -->\nold\n<!-- /results -->\n"
    out = render_text(md, tmp_path)
    assert "v <!-- value: demo rate -->1,234<!-- /value -->" in out  # 1234.5 rounds half to even
    assert "| row | −1.2 |" in out and "| none | — |" in out and "CPU time" in out
    assert render_text(out, tmp_path) == out  # idempotent
    with pytest.raises(KeyError):
        render_text("<!-- value: demo nope -->?<!-- /value -->", tmp_path)
    with pytest.raises(FileNotFoundError):
        render_text("<!-- results: absent t -->\n<!-- /results -->", tmp_path)
    with pytest.raises(ValueError):
        record(tmp_path / "x.json", name="x", command="c", method="guess")
