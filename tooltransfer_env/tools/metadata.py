"""A tool folder on disk: ``visual.obj``, ``collision_<i>.obj`` and ``tool.json``.

The built-in tools live in such folders (``models/tools/<name>/``, written by
:mod:`tooltransfer_env.tools.generate` and committed); user tools keep their meshes in the
same file names in the user cache.  ``tool.json`` holds the metadata a
:class:`~tooltransfer_env.tools.tool.Tool` is built from, plus how the assets were made.
Reading needs neither trimesh nor CoACD, so loading the registry stays light.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from tooltransfer_env.tools.tool import Tool

METADATA_FILE = "tool.json"
VISUAL_FILE = "visual.obj"
FORMAT_VERSION = 1


def collision_file(index: int) -> str:
    """File name of the ``index``-th convex collision piece."""
    return f"collision_{index}.obj"


def read_metadata(folder: Path) -> dict[str, Any]:
    """The parsed ``tool.json`` of a tool folder."""
    path = folder / METADATA_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{folder} is not a tool folder: it has no {METADATA_FILE}")
    metadata = json.loads(path.read_text())
    if metadata.get("format_version") != FORMAT_VERSION:
        raise ValueError(
            f"{path}: format_version {metadata.get('format_version')!r} is not the supported "
            f"{FORMAT_VERSION}; regenerate it"
        )
    return metadata


def load_tool(folder: Path) -> Tool:
    """Build the :class:`Tool` stored in ``folder``."""
    metadata = read_metadata(folder)
    return Tool(
        name=metadata["name"],
        description=metadata["description"],
        role=metadata["role"],
        visual_mesh=folder / metadata["visual_mesh"],
        collision_meshes=tuple(folder / name for name in metadata["collision_meshes"]),
        mass=metadata["mass"],
        com=metadata["com"],
        inertia=metadata["inertia"],
        grasp=metadata["grasp"],
        tooltips=metadata["tooltips"],
        task_tooltips=metadata["task_tooltips"],
        handle_width=metadata["handle_width"],
        rgba=tuple(metadata["rgba"]),
    )
