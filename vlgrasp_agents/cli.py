"""The ``vlgrasp`` command line: one entry point for the jobs a user runs."""

from __future__ import annotations

import argparse
import json
import platform
import sys
from collections.abc import Sequence


def _cmd_version(args: argparse.Namespace) -> int:
    import vlgrasp_env

    print(f"vlgrasp {vlgrasp_env.__version__}")
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    """The main job on the embedded defaults.

    Today it checks that both packages import and reports versions; it grows with the library (environment,
    shipped agent, evaluation GIF), and says plainly what it did.
    """
    import importlib

    report: dict[str, object] = {"python": platform.python_version()}
    for name in ("vlgrasp_env", "vlgrasp_agents", "gymnasium", "pybullet", "numpy", "torch"):
        module = importlib.import_module(name)
        report[name] = getattr(module, "__version__", "unknown")
    import vlgrasp_env

    report["env_ids"] = list(vlgrasp_env.ENV_IDS)
    report["status"] = (
        "import check only: both packages import; no environment is registered yet, "
        "so nothing was simulated or evaluated"
        if not vlgrasp_env.ENV_IDS
        else "environments registered"
    )
    print(json.dumps(report, indent=2))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="vlgrasp", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("version", help="print the installed version").set_defaults(func=_cmd_version)
    demo = sub.add_parser("demo", help="run the main job on the embedded defaults")
    demo.add_argument("--out", default="demo_out", help="output folder")
    demo.set_defaults(func=_cmd_demo)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
