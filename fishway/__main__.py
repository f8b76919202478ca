"""python -m fishway scene-keys: the page of every scene key (docs/scenes.md), from the schema."""

from __future__ import annotations

import argparse
import sys

from ._scene_doc import scene_keys_markdown


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m fishway", description=__doc__)
    sub = ap.add_subparsers(dest="command", required=True)
    sub.add_parser("scene-keys", help="print docs/scenes.md, every scene key with its type, default and meaning")
    ap.parse_args(argv)
    sys.stdout.write(scene_keys_markdown())
    return 0


if __name__ == "__main__":
    sys.exit(main())
