"""The guide stays true: README.md and docs/*.md hold what their committed data give
(`make docs`), every figure block appears once, links and pictures resolve, pages stay short."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from arms_cell.study import docs_tables
from arms_cell.study.docs_tables import BLOCKS, RUNS, begin_marker, bench_graph, load_run, pages, with_blocks

ROOT = Path(__file__).resolve().parents[1]
PAGES = pages(ROOT)
README_LINES, PAGE_LINES = 200, 400


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_the_page_is_what_its_data_give(page: Path) -> None:
    text = page.read_text()
    assert with_blocks(text, ROOT, str(page.relative_to(ROOT))) == text, "run `make docs`"


def test_every_generated_block_stands_on_one_page_once() -> None:
    """A figure is stated in one place: each block once in the whole guide."""
    found = {name: sum(page.read_text().count(begin_marker(name)) for page in PAGES) for name in BLOCKS}
    assert found == dict.fromkeys(BLOCKS, 1)


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_the_page_keeps_to_its_length(page: Path) -> None:
    limit = README_LINES if page.name == "README.md" else PAGE_LINES
    assert len(page.read_text().splitlines()) < limit


def _anchors(page: Path) -> set[str]:
    """GitHub's anchors of a Markdown page's headings."""
    heads = re.findall(r"^#+ (.+)$", page.read_text(), re.MULTILINE)
    return {re.sub(r"[^\w\- ]", "", h.strip().lower()).replace(" ", "-") for h in heads}


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_link_and_picture_of_the_page_resolves(page: Path) -> None:
    text = re.sub(r"```.*?```", "", page.read_text(), flags=re.DOTALL)
    broken = []
    for target in re.findall(r"\]\(([^)\s]+)\)", text):
        if re.match(r"^[a-z]+://", target):
            continue
        path, _, anchor = target.partition("#")
        file = (page.parent / path).resolve() if path else page
        if not file.exists():
            broken.append(target)
        elif anchor and file.suffix == ".md" and anchor not in _anchors(file):
            broken.append(target)
    assert not broken, f"{page.relative_to(ROOT)}: {broken}"


@pytest.mark.parametrize("name", RUNS)
def test_every_docs_run_is_committed_as_its_manifest_says(name: str) -> None:
    summary, record = load_run(ROOT, name)
    run = RUNS[name]
    assert (record["experiment"], tuple(record["set"])) == (run.experiment, run.sets), \
        f"docs/data/runs/{name} is not the run RUNS names: `python -m arms_cell.study.docs_tables --run {name}`"
    assert summary["experiment"] == run.experiment and summary["params_set"] == list(run.sets)


def test_the_speed_block_reads_bench_graph_and_names_what_it_misses(tmp_path: Path) -> None:
    committed = (ROOT / docs_tables.BENCH_GRAPH).read_text()
    path = tmp_path / docs_tables.BENCH_GRAPH
    path.parent.mkdir(parents=True)
    path.write_text(committed.replace('"graph_rtf": 0.', '"graph_rtf": 0.9'))
    assert "| ×0.9" in bench_graph(tmp_path)
    path.write_text(committed.replace('"graph_rtf"', '"graph_speed"'))
    with pytest.raises(ValueError, match="graph_rtf"):
        bench_graph(tmp_path)
    path.write_text("\n".join(line for line in committed.splitlines() if not line.startswith("#")))
    with pytest.raises(ValueError, match="# Measured"):
        bench_graph(tmp_path)


def test_a_run_whose_parameters_changed_is_marked_stale() -> None:
    _, record = load_run(ROOT, "exp2")
    changed = {**record, "values": {**record["values"], "camera.seed": -1, "no.such.parameter": 1}}
    del changed["values"]["tissue.backend"]
    assert docs_tables.stale_parameters(RUNS["exp2"], changed) == [
        "camera.seed", "tissue.backend (new)", "no.such.parameter (gone)"]


def _variation_summary(rms_mm: list[float], max_mm: list[float], damage: int = 0, links: int = 16) -> dict:
    return {"outcome": "separated", "muscle_damage": damage, "muscle_damage_max_depth_m": 0.002 * damage,
            "passages": [{"tracking_error_rms_m": r * 1e-3, "tracking_error_max_m": m * 1e-3, "links_cut": links,
                          "pulling_force_mean_n": 99.8, "pulling_force_std_n": 0.3} for r, m in zip(rms_mm, max_mm)]}


def test_the_variations_table_counts_the_cells_that_meet_each_claim(tmp_path: Path) -> None:
    """Two cells: one meets every claim, the other's experiment 2 passes 1 mm RMS and 2 mm max on
    its last passage, damages a muscle, and its experiment 1 is only 1.2 times worse there."""
    spec = tmp_path / docs_tables.VARIATIONS_SPEC
    spec.parent.mkdir(parents=True)
    spec.write_text("experiments: [1, 2]\ngrid:\n  vision.source: [geometric]\n"
                    "cells:\n  good: {}\n  bad: {tissue.material.young_modulus: 25000}\n")
    runs = {("good", 2): _variation_summary([0.4, 0.5], [1.2, 1.9]),
            ("good", 1): _variation_summary([0.9, 1.0], [2.0, 2.5]),
            ("bad", 2): _variation_summary([0.6, 1.1], [1.5, 2.4], damage=1),
            ("bad", 1): _variation_summary([1.2, 1.32], [2.0, 3.0])}
    folder = tmp_path / docs_tables.VARIATIONS_STUDY
    lines = ["key,experiment,runner,vision.source,cell,status"]
    for (cell, experiment), summary in runs.items():
        key = f"{cell}{experiment}"
        (folder / "runs" / key).mkdir(parents=True)
        (folder / "runs" / key / "summary.json").write_text(json.dumps(summary))
        lines.append(f"{key},{experiment},process,geometric,{cell},separated")
    (folder / "results.csv").write_text("\n".join(lines) + "\n")
    text = docs_tables.variations_table("geometric", contrast=1.5)(tmp_path)
    good = next(line for line in text.splitlines() if line.startswith("| `good`"))
    bad = next(line for line in text.splitlines() if line.startswith("| `bad`"))
    assert "| 0.40/0.50 | 1.20/1.90 | 0.90/1.00 | 2.0–2.2 | 0 / 0 |" in good
    assert "`tissue.material.young_modulus=25000`" in bad and "| 1.2–2.0 | 1 (2.0 mm deep) / 0 |" in bad
    assert ("Of the 2 cells, both experiments separate level by level (the same links in every passage) in 2; "
            "experiment 2's RMS is under 1 mm on every passage in 1 and its max under 2 mm on every passage in 1; "
            "neither experiment damages a muscle in 1; experiment 1's RMS is at least 1.5 times experiment 2's on "
            "every passage in 1.") in text
    assert "0 of the 4 runs" in text and "**stale**" in text  # these keys are not the spec's runs
