"""The link's modal analysis with its figures (the paper's Table I, Fig. 12 and Fig. 13).

Writes to --out: modes.json (as `trackchain modes --json`), link.vtu (mesh, node sets, mode
shapes for ParaView), fig12_mesh.png and fig13_modes.png; prints our table beside Table I.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from trackchain.app.args import HelpFormatter
from trackchain.app.cli import format_modes_table
from trackchain.errors import InputError
from trackchain.fe_link.link import analyse_link
from trackchain.io.files import write_json
from trackchain.io.vtu import write_mesh_vtu
from trackchain.params import MESH_NAMES, load_params
from trackchain.visuals.link import draw_mesh, draw_modes


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=HelpFormatter)
    ap.add_argument("--config", default=None, help="parameter file (default: paper vehicle)")
    ap.add_argument("--mesh", default="paper", help=f"{'|'.join(MESH_NAMES)}")
    ap.add_argument("--n", type=int, default=10, help="number of elastic modes")
    ap.add_argument("--out", default="results/link_modes", help="output directory")
    args = ap.parse_args(argv)
    try:
        params = load_params(args.config)
        params.link.mesh.get(args.mesh)
        result = analyse_link(params.link, args.mesh, args.n)
    except InputError as exc:
        print(f"link_modes: bad input: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out)
    summary = result.summary()
    write_json(out / "modes.json", summary)
    write_mesh_vtu(out / "link.vtu", result.fe.mesh, result.modes.shapes,
                   result.modes.frequencies_hz)
    draw_mesh(result.fe.mesh, out / "fig12_mesh.png")
    draw_modes(result.fe.mesh, result.modes.shapes, result.modes.frequencies_hz, result.kinds,
               out / "fig13_modes.png")
    print(format_modes_table(summary))
    print(f"written: {out}/modes.json, link.vtu, fig12_mesh.png, fig13_modes.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
