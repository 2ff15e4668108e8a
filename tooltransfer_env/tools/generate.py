"""Regenerate the built-in tools' assets: ``python -m tooltransfer_env.tools.generate``.

For each design in :mod:`tooltransfer_env.tools.designs` this builds the watertight visual
mesh, its mass properties, and the CoACD convex pieces, and writes ``models/tools/<name>/``
with the versions of the generator's dependencies that made them (``tool.json``,
``generation.versions``).  The run is deterministic (CoACD is seeded): under the recorded
versions a rerun reproduces the committed files exactly.  ``--check`` regenerates into a
temporary folder and compares (:mod:`tooltransfer_env.tools.asset_check`): exactly under the
recorded versions, by invariants under others.  Nothing calls this at import or install time:
the outputs are committed.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import tempfile
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from tooltransfer_env import assets
from tooltransfer_env.tools import meshes
from tooltransfer_env.tools.asset_check import ToolCheck, check_tool, installed_versions
from tooltransfer_env.tools.designs import DESIGNS, ToolDesign
from tooltransfer_env.tools.metadata import (
    FORMAT_VERSION,
    METADATA_FILE,
    VISUAL_FILE,
    collision_file,
)
from tooltransfer_env.validation import check_choice


@dataclasses.dataclass(frozen=True)
class GenerationReport:
    """What one tool's generation produced (printed by the command, used by the perf bench)."""

    name: str
    pieces: int
    volume_ratio: float
    mass: float
    coacd_seconds: float


def _floats(values: Any) -> Any:
    return np.asarray(values, dtype=np.float64).tolist()


def write_tool_folder(
    folder: Path,
    design: ToolDesign,
    visual: trimesh.Trimesh,
    pieces: Sequence[trimesh.Trimesh],
    mass_properties: meshes.MassProperties,
    generation: Mapping[str, Any],
) -> Path:
    """Write a tool folder (meshes and ``tool.json``); returns the metadata file's path."""
    folder.mkdir(parents=True, exist_ok=True)
    for stale in folder.glob("collision_*.obj"):
        stale.unlink()
    meshes.write_obj(visual, folder / VISUAL_FILE)
    for index, piece in enumerate(pieces):
        meshes.write_obj(piece, folder / collision_file(index))
    metadata = {
        "format_version": FORMAT_VERSION,
        "name": design.name,
        "description": design.description,
        "role": design.role,
        "visual_mesh": VISUAL_FILE,
        "collision_meshes": [collision_file(i) for i in range(len(pieces))],
        "mass": mass_properties.mass,
        "com": _floats(mass_properties.com),
        "inertia": _floats(mass_properties.inertia),
        "grasp": _floats(design.grasp),
        "handle_width": meshes.width_at_grasp(visual, design.grasp),
        "rgba": [float(c) for c in design.rgba],
        "tooltips": {key: _floats(pose) for key, pose in design.tooltips.items()},
        "task_tooltips": dict(design.task_tooltips),
        "generation": dict(generation),
    }
    path = folder / METADATA_FILE
    path.write_text(json.dumps(metadata, indent=2) + "\n")
    return path


def generate_tool(design: ToolDesign, out_dir: Path) -> GenerationReport:
    """Build one design's assets into ``out_dir / design.name``."""
    visual = meshes.solid_of(design.parts)
    mass_properties = meshes.parts_mass_properties(design.parts)
    start = time.perf_counter()
    decomposition = meshes.decompose(visual, design.coacd_threshold, design.coacd_max_pieces)
    seconds = time.perf_counter() - start
    generation = {
        "coacd_threshold": decomposition.threshold,
        "coacd_max_pieces": design.coacd_max_pieces,
        "coacd_seed": meshes.COACD_SEED,
        "coacd_mcts_iterations": meshes.COACD_MCTS_ITERATIONS,
        "coacd_resolution": meshes.COACD_RESOLUTION,
        "visual_volume": float(visual.volume),
        "pieces_union_volume_ratio": decomposition.volume_ratio,
        "materials": {part.material: part.density for part in design.parts},
        "versions": installed_versions(),
    }
    write_tool_folder(
        out_dir / design.name, design, visual, decomposition.pieces, mass_properties, generation
    )
    return GenerationReport(
        name=design.name,
        pieces=len(decomposition.pieces),
        volume_ratio=decomposition.volume_ratio,
        mass=mass_properties.mass,
        coacd_seconds=seconds,
    )


def generate(
    out_dir: Path | None = None, names: Sequence[str] | None = None
) -> list[GenerationReport]:
    """Regenerate the named built-in tools (all by default) into ``out_dir``.

    ``out_dir`` defaults to the packaged ``models/tools`` folder.
    """
    out_dir = assets.tools_dir() if out_dir is None else Path(out_dir)
    return [generate_tool(DESIGNS[name](), out_dir) for name in _tool_names(names)]


def _tool_names(names: Sequence[str] | None) -> list[str]:
    return list(DESIGNS) if names is None else [check_choice("tool", n, DESIGNS) for n in names]


def check(names: Sequence[str] | None = None) -> list[ToolCheck]:
    """Regenerate the named tools (all by default) in a temporary folder; check the committed."""
    with tempfile.TemporaryDirectory(prefix="tooltransfer-generate-") as scratch:
        return [
            check_tool(
                DESIGNS[report.name](),
                assets.tools_dir() / report.name,
                Path(scratch) / report.name,
            )
            for report in generate(Path(scratch), names)
        ]


# Exit statuses of --check.
REPRODUCED, FAILED, NOT_EXACT = 0, 1, 3

EPILOG = f"""\
--check exits {REPRODUCED} when every tool is reproduced exactly under the recorded versions,
{NOT_EXACT} when the installed versions differ from the recorded ones and the invariants hold
(the differences are listed), {FAILED} when anything failed."""


def main(argv: Sequence[str] | None = None) -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(
        description=__doc__.splitlines()[0],
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--out", type=Path, default=None, help="output folder (default: models/tools)"
    )
    parser.add_argument(
        "--check",
        action="store_true",
        help="regenerate in a temporary folder and compare with the committed assets",
    )
    parser.add_argument(
        "tools", nargs="*", help=f"tools to build (default: all of {', '.join(DESIGNS)})"
    )
    args = parser.parse_args(argv)
    if args.check:
        if args.out is not None:
            parser.error("--check compares with the committed assets; it takes no --out")
        results = check(args.tools or None)
        print("\n".join(result.report() for result in results))
        if not all(result.passed for result in results):
            sys.exit(FAILED)
        sys.exit(REPRODUCED if all(result.exact for result in results) else NOT_EXACT)
    for report in generate(args.out, args.tools or None):
        print(
            f"{report.name:12s} {report.pieces:3d} pieces  union/visual volume "
            f"{report.volume_ratio:.3f}  mass {report.mass:.3f} kg  "
            f"CoACD {report.coacd_seconds:.1f} s"
        )


if __name__ == "__main__":
    main()
