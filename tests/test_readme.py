"""The README states only what the committed results files say, and gives the commands CI runs."""

from pathlib import Path

from benchmarks import report

ROOT = Path(__file__).resolve().parent.parent


def test_readme_benchmark_block_matches_the_results_files() -> None:
    readme = (ROOT / "README.md").read_text()
    block = readme.split(report.START, 1)[1].split(report.END, 1)[0].strip()
    assert block == report.render().strip(), "run `python -m benchmarks.report --update` and commit README.md"


def test_readme_gives_the_test_command_that_ci_runs() -> None:
    ci = (ROOT / ".ci" / "run").read_text()
    command = ci.split("TEST_COMMAND='", 1)[1].split("'", 1)[0]
    assert command in (ROOT / "README.md").read_text()
