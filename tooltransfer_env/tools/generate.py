"""Regenerate the built-in tools' assets: ``python -m tooltransfer_env.tools.generate``.

For each design in :mod:`tooltransfer_env.tools.designs` this builds the watertight visual
mesh, its mass properties, and the CoACD convex pieces, and writes ``models/tools/<name>/``.
The run is deterministic (CoACD is seeded), so rerunning it reproduces the committed files.
Nothing calls this at import or install time: the outputs are committed.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.metadata
import json
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from tooltransfer_env import assets
from tooltransfer_env.tools import meshes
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
        "versions": {
            pkg: importlib.metadata.version(pkg) for pkg in ("trimesh", "coacd", "manifold3d")
        },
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
    names = list(DESIGNS) if names is None else [check_choice("tool", n, DESIGNS) for n in names]
    return [generate_tool(DESIGNS[name](), out_dir) for name in names]


def main(argv: Sequence[str] | None = None) -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--out", type=Path, default=None, help="output folder (default: models/tools)"
    )
    parser.add_argument(
        "tools", nargs="*", help=f"tools to build (default: all of {', '.join(DESIGNS)})"
    )
    args = parser.parse_args(argv)
    for report in generate(args.out, args.tools or None):
        print(
            f"{report.name:12s} {report.pieces:3d} pieces  union/visual volume "
            f"{report.volume_ratio:.3f}  mass {report.mass:.3f} kg  "
            f"CoACD {report.coacd_seconds:.1f} s"
        )


if __name__ == "__main__":
    main()
