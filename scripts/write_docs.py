"""Write the generated parts of the documentation: docs/results.md (the HDF5 layouts) from
the run record's description in trackchain/io/schema.py."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from trackchain.io.files import atomic_path
from trackchain.io.schema import layout_markdown

DOCS = Path(__file__).resolve().parents[1] / "docs"


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default=str(DOCS / "results.md"), help="file to write "
                    "(default: docs/results.md)")
    args = ap.parse_args(argv)
    with atomic_path(args.out) as tmp:
        tmp.write_text(layout_markdown())
    print(f"written: {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
