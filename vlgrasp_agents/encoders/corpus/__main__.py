"""What the corpus holds: ``python -m vlgrasp_agents.encoders.corpus [--json] [--sheet PNG]``.

Prints the instance and category counts (per source and per general label); ``--sheet`` also renders a few
corpus scenes the way pretraining does and tiles their crops, each with its instance's first label.
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path
from typing import Any

from vlgrasp_agents.encoders.corpus import CATEGORIES, sample_instances, unseen_matches


def summary() -> dict[str, Any]:
    objects = sample_instances()
    general = Counter(g for o in objects for g in o.general_labels)
    return {
        "instances": len(objects),
        "from_catalog_categories": sum(o.source == "catalog" for o in objects),
        "further_instances": sum(o.source == "further" for o in objects),
        "further_categories": len(CATEGORIES),
        "distinct_labels": len({label for o in objects for label in o.labels}),
        "instances_per_general_label": dict(sorted(general.items())),
        "unseen_copies": unseen_matches(objects),
    }


def contact_sheet(path: Path, scenes: int = 6, columns: int = 8, rows: int = 6) -> Path:
    """Tile crops of ``scenes`` corpus scenes (seeds outside every pretraining range) with labels."""
    import numpy as np
    from PIL import Image, ImageDraw

    from vlgrasp_agents.encoders.corpus import corpus_catalog
    from vlgrasp_agents.encoders.data import generate
    from vlgrasp_env.atomic import atomic_path

    objects = {o.name: o for o in sample_instances()}
    data = generate(list(range(900_000, 900_000 + scenes)), catalog=corpus_catalog(), progress=False)
    cell, caption = 96, 14
    sheet = Image.new("RGB", (columns * cell, rows * (cell + caption)), "white")
    draw = ImageDraw.Draw(sheet)
    for k in range(min(len(data), columns * rows)):
        x, y = (k % columns) * cell, (k // columns) * (cell + caption)
        crop = Image.fromarray(np.asarray(data.crops[k])).resize((cell, cell), Image.Resampling.NEAREST)
        sheet.paste(crop, (x, y))
        draw.text((x + 2, y + cell), objects[str(data.names[k])].labels[0][:16], fill="black")
    with atomic_path(path, suffix=".png") as temp:
        sheet.save(temp, format="PNG")
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m vlgrasp_agents.encoders.corpus", description=__doc__)
    parser.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    parser.add_argument("--sheet", type=Path, default=None, help="write a contact sheet of crops (PNG)")
    args = parser.parse_args(argv)
    info = summary()
    if args.json:
        print(json.dumps(info))
    else:
        for key, value in info.items():
            print(f"{key}: {value}")
    if args.sheet is not None:
        print(f"wrote {contact_sheet(args.sheet)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
