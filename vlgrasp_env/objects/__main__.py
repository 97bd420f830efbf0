"""Command line for the object catalog.

    python -m vlgrasp_env.objects info [--json]                 counts per split and keyword type
    python -m vlgrasp_env.objects sheet --out docs/objects.png  render every object with its name
    python -m vlgrasp_env.objects build [--json]                timed fresh build, determinism, load times
    python -m vlgrasp_env.objects check [--json]                drop every object; vessels hold a ball
    python -m vlgrasp_env.objects table                         the catalog as a Markdown table

Each command can take ``--labels FILE --folder DIR`` to work on an external catalog instead.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import statistics
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from vlgrasp_env.objects.catalog import CATALOG_VERSION, ObjectCatalog, generator_hash
from vlgrasp_env.objects.spec import SPLITS


def _catalog(args: argparse.Namespace) -> ObjectCatalog:
    if args.labels:
        return ObjectCatalog.from_directory(args.folder or Path(args.labels).parent, args.labels)
    return ObjectCatalog.default()


def info(catalog: ObjectCatalog) -> dict[str, Any]:
    """Objects per split, keywords per split and type, and the keyword lists themselves."""
    from vlgrasp_env.language import KEYWORD_TYPES, keyword_table

    out: dict[str, Any] = {"source": catalog.source, "objects": {}, "keywords": {}, "keyword_lists": {}}
    if catalog.source == "procedural":
        out["catalog_version"] = CATALOG_VERSION
        out["generator_hash"] = generator_hash()
    for split in SPLITS:
        specs = catalog.specs(split)
        table = keyword_table(specs)
        out["objects"][split] = len(specs)
        out["keywords"][split] = {t: len(table[t]) for t in KEYWORD_TYPES}
        out["keywords"][split]["total"] = sum(len(table[t]) for t in KEYWORD_TYPES)
        out["keyword_lists"][split] = table
    seen = keyword_table(catalog.specs("seen"))
    unseen = keyword_table(catalog.specs("unseen"))
    out["unseen_only_keywords"] = {t: sorted(set(unseen[t]) - set(seen[t])) for t in KEYWORD_TYPES}
    out["concave"] = [s.name for s in catalog.specs() if s.concave]
    longest = [max(s.extents) for s in catalog.specs()]
    narrowest = [min(s.extents) for s in catalog.specs()]
    out["longest_side_m"] = {"min": min(longest), "max": max(longest)}
    out["narrowest_width_m_max"] = max(narrowest)
    out["mass_kg"] = {
        "min": min(s.mass for s in catalog.specs()),
        "max": max(s.mass for s in catalog.specs()),
    }
    frictions = [s.friction for s in catalog.specs()]
    out["friction"] = {"min": min(frictions), "max": max(frictions)}
    return out


def _tree_hash(folder: Path) -> str:
    h = hashlib.sha256()
    for path in sorted(p for p in folder.rglob("*") if p.is_file() and p.suffix in {".urdf", ".obj"}):
        h.update(str(path.relative_to(folder)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def build_report(names: Sequence[str] | None = None, progress: bool = True) -> dict[str, Any]:
    """Build the procedural catalog twice into fresh folders (timed), compare bytes, time loading each."""
    from vlgrasp_env.objects import library
    from vlgrasp_env.sim import Sim

    names = list(names or sorted(library._DEFS_BY_NAME))
    out: dict[str, Any] = {"objects": len(names)}
    hashes = []
    with tempfile.TemporaryDirectory(prefix="vlgrasp-build-") as tmp:
        for k in range(2):
            target = Path(tmp) / f"build{k}"
            library.parts.cache_clear()
            t0 = time.perf_counter()
            iterator: Any = names
            if progress:
                from tqdm import tqdm

                iterator = tqdm(names, desc=f"build {k + 1}/2", unit="obj")
            paths = [library.build_urdf(n, target) for n in iterator]
            out.setdefault("build_seconds", []).append(round(time.perf_counter() - t0, 3))
            hashes.append(_tree_hash(target))
        out["byte_identical"] = hashes[0] == hashes[1]
        size = sum(p.stat().st_size for p in (Path(tmp) / "build0").rglob("*") if p.is_file())
        out["size_mb"] = round(size / 1e6, 2)
        sim = Sim()
        try:
            bullet = sim.bullet
            times = []
            for path in paths:
                t0 = time.perf_counter()
                body = bullet.loadURDF(str(path))
                times.append(time.perf_counter() - t0)
                bullet.removeBody(body)
        finally:
            sim.close()
    out["load_seconds"] = {"median": round(statistics.median(times), 4), "max": round(max(times), 4)}
    return out


def check_report(catalog: ObjectCatalog, seeds: Sequence[int] = (0,)) -> dict[str, Any]:
    """Drop every object (once per seed) and test every concave object with a ball."""
    from vlgrasp_env.objects.checks import drop_all, holds_ball

    drops = [r for seed in seeds for r in drop_all(catalog, catalog.names(), seed=seed)]
    failed = sorted({r.name for r in drops if not r.ok})
    rest = [r.rest_time for r in drops if r.rest_time is not None]
    vessels = [s.name for s in catalog.specs() if s.concave]
    spilled = [n for n in vessels if not holds_ball(catalog, n)]
    step_ms = _clutter_costs(catalog, vessels, seeds)
    return {
        "drops": len(drops),
        "settled_inside_within_2s": sum(r.ok for r in drops),
        "failed": failed,
        "rest_time_s": {"median": round(statistics.median(rest), 3), "max": round(max(rest), 3)}
        if rest
        else None,
        "vessels": len(vessels),
        "vessels_holding_ball": len(vessels) - len(spilled),
        "spilled": spilled,
        "clutter_ms_per_step": step_ms,
    }


def _clutter_costs(catalog: ObjectCatalog, vessels: Sequence[str], seeds: Sequence[int]) -> dict[str, float]:
    """Median ms per physics step of 15-object piles: convex objects only, and 10 convex + 5 vessels."""
    import numpy as np

    from vlgrasp_env.objects.checks import clutter_step_ms

    convex = [n for n in catalog.names() if n not in set(vessels)]
    out: dict[str, list[float]] = {"convex_only": [], "with_5_concave": []}
    for seed in seeds:
        rng = np.random.default_rng(seed)
        plain = [str(n) for n in rng.choice(convex, 15, replace=False)]
        mixed = plain[:10] + [str(n) for n in rng.choice(list(vessels), min(5, len(vessels)), replace=False)]
        out["convex_only"].append(clutter_step_ms(catalog, plain, seed))
        if vessels:
            out["with_5_concave"].append(clutter_step_ms(catalog, mixed, seed))
    return {k: round(statistics.median(v), 3) for k, v in out.items() if v}


def markdown_table(catalog: ObjectCatalog) -> str:
    """One row per object: split, attributes, mass and size, for docs/objects.md."""
    rows = [
        "| name | split | labels | general labels | colours | shapes | functions | mass (kg) | size (cm) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for s in catalog.specs():
        size = " x ".join(f"{100 * e:.1f}" for e in s.extents)
        cells = [s.name, s.split, ", ".join(s.labels), ", ".join(s.general_labels), ", ".join(s.colors),
                 ", ".join(s.shapes), ", ".join(s.functions), f"{s.mass:.3f}", size]  # fmt: skip
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows)


def _print(result: dict[str, Any], as_json: bool) -> None:
    if as_json:
        print(json.dumps(result, sort_keys=True))
    else:
        for key, value in result.items():
            print(f"{key}: {value}")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m vlgrasp_env.objects", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for name, helptext in (
        ("info", "counts per split and keyword type"),
        ("sheet", "render the contact sheet"),
        ("build", "timed fresh build (procedural catalog)"),
        ("check", "drop test and ball-in-vessel test"),
        ("table", "the catalog as a Markdown table"),
    ):
        p = sub.add_parser(name, help=helptext)
        p.add_argument("--json", action="store_true", help="print one JSON object")
        p.add_argument("--labels", help="metadata file of an external catalog")
        p.add_argument("--folder", help="URDF folder of the external catalog (default: the file's folder)")
        if name == "sheet":
            p.add_argument("--out", type=Path, default=Path("docs/objects.png"))
            p.add_argument("--tile", type=int, default=160)
            p.add_argument("--columns", type=int, default=10)
        if name == "check":
            p.add_argument("--seeds", type=int, default=1, help="drop every object this many times")
    args = parser.parse_args(argv)
    if args.command == "build":
        if args.labels:
            parser.error("build works on the procedural catalog only")
        _print(build_report(progress=not args.json), args.json)
        return 0
    catalog = _catalog(args)
    if args.command == "info":
        _print(info(catalog), args.json)
    elif args.command == "sheet":
        from vlgrasp_env.objects.sheet import write_sheet

        out = write_sheet(catalog, args.out, progress=not args.json, tile=args.tile, columns=args.columns)
        _print({"sheet": str(out), "objects": len(catalog)}, args.json)
    elif args.command == "table":
        print(markdown_table(catalog))
    elif args.command == "check":
        result = check_report(catalog, seeds=range(args.seeds))
        _print(result, args.json)
        return 0 if not result["failed"] and not result["spilled"] else 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
