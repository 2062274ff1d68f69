"""A user's bottle in one command: one mesh in, a bottle folder the env and the evaluation take out.

    python -m vtao_lib.figures.import_bottle MESH OUT_FOLDER [--neck-height H] [--units mm|m] [--up x|y|z]

MESH is one mesh of the whole bottle (OBJ, STL, PLY, ...; open in places, the cap not separate, as ShapeNet's
are). It is read in metres or millimetres (detected: over 2 m long read as metres means millimetres), stood
upright (its longest extent, or --up, as the axis; the base at the end farther from the neck), cut at the
neck line (the rise from the neck to the cap in the radius profile, or --neck-height, metres above the
base), repaired and checked (``vtao_lib.assets.bottle_import``). OUT_FOLDER gets body.stl and
cap.stl (the bottle frame: metres, z up, the base at z = 0), preview.png (the parts, the neck line and the
radius profile) and import.json (the commit, the settings, every repair, the dimensions); a folder this
command wrote before is replaced whole. What cannot be repaired is refused (exit 1) naming the check, the
value measured and what was expected. The folder is a bottle for ``--bottles`` (``vtao_lib.eval.protocol``)
and the env's ``bottles=``; a folder of such folders is a set of them. This command lives in ``figures/`` as
the package's layering puts a command that draws a figure here.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from vtao_lib.assets.bottle_import import AXES, UNITS, check_replaceable, import_mesh, write_bottle
from vtao_lib.assets.bottles import BottleMeshError
from vtao_lib.atomic import replacing_folder
from vtao_lib.figures.task import bottle_preview
from vtao_lib.provenance import require_commit

COMMAND = "vtao_lib.figures.import_bottle"
PREVIEW_FILE = "preview.png"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("mesh", type=Path, help="one mesh of the whole bottle")
    parser.add_argument("out", type=Path, help="the bottle folder to write (named after the bottle)")
    parser.add_argument(
        "--neck-height", type=float, default=None, help="metres above the base (default: found)"
    )
    parser.add_argument("--units", choices=sorted(UNITS), default=None, help="default: detected")
    parser.add_argument(
        "--up", choices=sorted(AXES), default=None, help="the bottle's axis (default: longest)"
    )
    args = parser.parse_args(argv)
    commit = require_commit(COMMAND)
    try:
        check_replaceable(args.out)
        imported = import_mesh(args.mesh, args.out.name, args.units, args.up, args.neck_height)
    except (BottleMeshError, FileNotFoundError) as error:
        sys.exit(f"{COMMAND}: refused: {error}")
    provenance = {"commit": commit, "config": imported.settings, "created_by": COMMAND}
    with replacing_folder(args.out) as folder:
        write_bottle(imported, folder, provenance)
        bottle_preview(imported, folder / PREVIEW_FILE, provenance)
    for line in (
        f"wrote {args.out}: neck at {imported.neck_height * 1e3:.1f} mm ({imported.settings['neck']})",
        f"units: {imported.settings['units']}",
        f"axis: {imported.settings['up']}",
        *imported.notes,
    ):
        print(line)


if __name__ == "__main__":
    main()
