"""The README states only what the committed results files say, and gives the commands CI runs."""

from pathlib import Path

from benchmarks import report

ROOT = Path(__file__).resolve().parent.parent


def test_readme_and_benchmark_page_match_the_results_files() -> None:
    fix = "run `python -m benchmarks.report --update` and commit README.md and docs/*.md"
    assert report.generated_block(report.README) == report.render(report.HEADLINE).strip(), fix
    assert report.generated_block(report.BENCHMARKS_DOC) == report.render().strip(), fix
    objects = report.generated_block(report.GRASPING_DOC, report.OBJECTS_START, report.OBJECTS_END)
    assert objects == report.per_object_table().strip(), fix


def test_the_per_object_table_marks_objects_below_the_bar(tmp_path: Path, monkeypatch) -> None:
    import json

    (tmp_path / "grasp_quality.json").write_text(
        json.dumps(
            {
                "poses_per_object": 5,
                "seed": 0,
                "per_object_top1_bar": 0.8,
                "per_object": {
                    "pear": {"split": "seen", "poses": 5, "top1": 1.0, "top10": 0.9},
                    "eraser": {"split": "seen", "poses": 5, "top1": 0.6, "top10": 0.4},
                },
            }
        )
    )
    monkeypatch.setattr(report, "RESULTS", tmp_path)
    table = report.per_object_table()
    assert "| eraser | seen | **60.0%** | 40.0% |" in table
    assert "| pear | seen | 100.0% | 90.0% |" in table
    assert table.index("eraser") < table.index("pear")


def test_the_readme_stays_short_and_links_every_doc_page() -> None:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(readme.splitlines()) <= 200
    for page in sorted((ROOT / "docs").glob("*.md")):
        assert f"(docs/{page.name})" in readme, f"README.md does not link docs/{page.name}"


def test_an_unknown_section_is_named() -> None:
    import pytest

    with pytest.raises(ValueError, match="no benchmark section"):
        report.render(["Nothing of the kind"])


def test_readme_gives_the_test_command_that_ci_runs() -> None:
    ci = (ROOT / ".ci" / "run").read_text()
    command = ci.split("TEST_COMMAND='", 1)[1].split("'", 1)[0]
    assert command in (ROOT / "README.md").read_text()


def test_seed_spread_reads_mean_and_std_only_once_two_seeds_are_evaluated() -> None:
    from benchmarks.report import seed_spread

    fmt = seed_spread("success_rate", "seen")
    two = {
        "requested": 3,
        "evaluated": 2,
        "success_rate_mean": {"seen": 0.8, "unseen": 0.7},
        "success_rate_std": {"seen": 0.05, "unseen": 0.1},
    }
    assert fmt(two) == "80.0% ± 5.0% (2 of 3 seeds)"
    assert fmt({**two, "evaluated": 1}) == "n/a"
    assert fmt(None) == "n/a"
    motions = seed_spread("motion_number", "unseen", scale=1.0, digits=2)
    assert motions({**two, "motion_number_mean": {"unseen": 3.5}, "motion_number_std": {"unseen": 0.25}}) == (
        "3.50 ± 0.25 (2 of 3 seeds)"
    )
