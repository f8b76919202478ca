"""python -m fishway scene-keys | series-columns: the page of every scene key (docs/scenes.md) or
of the fishway series' shared columns (docs/series.md), from the schema."""

from __future__ import annotations

import argparse
import sys

from ._gauges import series_columns_markdown
from ._scene_doc import scene_keys_markdown


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m fishway", description=__doc__)
    sub = ap.add_subparsers(dest="command", required=True)
    sub.add_parser("scene-keys", help="print docs/scenes.md, every scene key with its type, default and meaning")
    sub.add_parser("series-columns", help="print docs/series.md, the columns both solvers' fishway series share")
    a = ap.parse_args(argv)
    sys.stdout.write(scene_keys_markdown() if a.command == "scene-keys" else series_columns_markdown())
    return 0


if __name__ == "__main__":
    sys.exit(main())
