"""Developer and CI sessions. `nox -s tests` is the default test suite; see README for the rest.

The exact torch build is pinned here, not in the library's metadata: torch 2.13.0 is the CPU wheel this
project is developed and tested with (it works beside transformers as long as no torchvision is installed).
The `clip` session needs torchvision, so it uses the matched pair torch 2.14.1 / torchvision 0.29.1.
"""

from __future__ import annotations

import os
from pathlib import Path

import nox

nox.options.sessions = ["lint", "typing", "tests"]
nox.options.reuse_venv = "yes"

TORCH_CPU = "torch==2.13.0"
TORCH_WITH_VISION = ("torch==2.14.1", "torchvision==0.29.1")
OFFLINE = {"HF_HUB_OFFLINE": "1", "TRANSFORMERS_OFFLINE": "1", "TOKENIZERS_PARALLELISM": "false"}
ROOT = Path(__file__).parent


def _install(session: nox.Session, extras: str = "agents,dev", torch: tuple[str, ...] = (TORCH_CPU,)) -> None:
    session.install(*torch)
    session.install("-e", f".[{extras}]")


@nox.session
def tests(session: nox.Session) -> None:
    """The default suite (everything not marked slow, clip or cluster); finishes in minutes on 2 cores."""
    _install(session)
    Path("reports").mkdir(exist_ok=True)
    session.run("pytest", "--junitxml=reports/junit.xml", *session.posargs, env=OFFLINE)


@nox.session
def slow(session: nox.Session) -> None:
    """Tests marked slow (soak runs, full builds)."""
    _install(session)
    session.run("pytest", "-m", "slow", *session.posargs, env=OFFLINE)


@nox.session
def clip(session: nox.Session) -> None:
    """Tests of the open_clip encoder; needs torchvision, hence the other torch build."""
    _install(session, extras="agents,clip,dev", torch=TORCH_WITH_VISION)
    session.run("pytest", "-m", "clip", *session.posargs, env=OFFLINE)


@nox.session
def cluster(session: nox.Session) -> None:
    """Tests of the Ray executor (marked cluster), on a Ray of 2 CPUs that the tests start."""
    _install(session, extras="agents,cluster,dev")
    session.run("pytest", "-m", "cluster", *session.posargs, env=OFFLINE)


@nox.session
def lint(session: nox.Session) -> None:
    """ruff check and ruff format --check."""
    session.install("ruff>=0.6")
    session.run("ruff", "check", ".")
    session.run("ruff", "format", "--check", ".")


@nox.session
def typing(session: nox.Session) -> None:
    """mypy on both packages."""
    _install(session)
    session.run("mypy", env=OFFLINE)


@nox.session
def demo(session: nox.Session) -> None:
    """The main job on the embedded defaults."""
    _install(session)
    session.run("vlgrasp", "demo", "--out", "demo_out", *session.posargs, env=OFFLINE)


BENCHMARKS = (
    "env_speed",
    "robot_agreement",
    "oracle",
    "grasp_quality",
    "encoder_zeroshot",
    "synthetic_grounding",
    "train_speed",
    "random_scenes",
    "replay_memory",
)


@nox.session
def bench(session: nox.Session) -> None:
    """Every benchmark (or those named after --); results go to benchmarks/results/, tables to README."""
    _install(session)
    names = session.posargs or [name for name in BENCHMARKS if (ROOT / "benchmarks" / f"{name}.py").exists()]
    for name in names:
        session.run("python", "-m", f"benchmarks.{name}", "--json", env={**OFFLINE, **os.environ})
    session.run("python", "-m", "benchmarks.report", "--update")
