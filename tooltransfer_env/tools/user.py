"""User tools from mesh files: validation, CoACD decomposition, a content-hash cache.

``tool_from_mesh`` loads an OBJ/STL/PLY file with trimesh and runs named checks, each of
which raises ``ValueError("<check> check failed: ...")``:

* ``format``: the file exists and is ``.obj``, ``.stl`` or ``.ply``;
* ``non-empty``: the file has bytes;
* ``mesh``: trimesh reads the file as a triangle mesh with vertices and faces;
* ``finite``: no vertex is NaN or infinite;
* ``watertight``: the mesh is closed, or becomes closed after merging duplicate vertices
  and filling holes, and encloses a positive volume;
* ``size``: its largest extent is between 1 cm and 1 m (the mesh must be in metres);
* ``grasp``: the TCP's closing line crosses the mesh (so the fingers close on something).

The repaired mesh and its CoACD pieces are cached under ``<cache>/meshes/<sha256 of the file
and the processing settings>/``, where ``<cache>`` is ``$TOOLTRANSFER_CACHE``, else
``$XDG_CACHE_HOME/tooltransfer_env``, else ``~/.cache/tooltransfer_env``.  A second call with
the same file skips CoACD.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import trimesh
from numpy.typing import ArrayLike

from tooltransfer_env import geometry
from tooltransfer_env.tools import meshes
from tooltransfer_env.tools.metadata import VISUAL_FILE, collision_file
from tooltransfer_env.tools.registry import register as register_tool
from tooltransfer_env.tools.tool import DEFAULT_RGBA, Tool

CACHE_ENV = "TOOLTRANSFER_CACHE"
MESH_FORMATS: tuple[str, ...] = ("obj", "ply", "stl")
MIN_SIZE, MAX_SIZE = 0.01, 1.0
# Thresholds tried in order until the pieces' union is within the volume tolerance.
USER_COACD_THRESHOLDS: tuple[float, ...] = (0.05, 0.03, 0.02)
USER_MAX_PIECES = 16
CACHE_FORMAT = 1
_CACHE_FILE = "decomposition.json"


def cache_dir() -> Path:
    """The user cache directory (not created here)."""
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "tooltransfer_env"


def _fail(check: str, message: str) -> ValueError:
    return ValueError(f"{check} check failed: {message}")


def load_mesh(path: str | Path) -> trimesh.Trimesh:
    """Load and validate a user mesh (see the module docstring for the checks)."""
    path = Path(path)
    suffix = path.suffix.lower().lstrip(".")
    if suffix not in MESH_FORMATS:
        raise _fail(
            "format", f"{path.name!r} is not a mesh file; valid formats: {', '.join(MESH_FORMATS)}"
        )
    if not path.is_file():
        raise _fail("format", f"no such file: {path}")
    if path.stat().st_size == 0:
        raise _fail("non-empty", f"{path} is an empty file")
    try:
        mesh = trimesh.load(path, file_type=suffix, process=False, force="mesh")
    except Exception as error:  # trimesh raises many types for unreadable input
        raise _fail(
            "mesh", f"trimesh cannot read {path} as a {suffix.upper()} mesh ({error})"
        ) from error
    if not isinstance(mesh, trimesh.Trimesh):
        raise _fail("mesh", f"{path} holds no triangle mesh (got {type(mesh).__name__})")
    if len(mesh.vertices) == 0 or len(mesh.faces) == 0:
        raise _fail(
            "mesh",
            f"trimesh found {len(mesh.vertices)} vertices and {len(mesh.faces)} faces in {path}: "
            f"it is not a {suffix.upper()} mesh",
        )
    bad = ~np.all(np.isfinite(mesh.vertices), axis=1)
    if np.any(bad):
        raise _fail("finite", f"{path} has {int(bad.sum())} vertices with NaN or inf coordinates")
    mesh = _watertight(mesh, path)
    largest = float(np.max(mesh.extents))
    if not MIN_SIZE <= largest <= MAX_SIZE:
        raise _fail(
            "size",
            f"{path} is {largest:g} m across; tools must be between {MIN_SIZE} and {MAX_SIZE} m "
            "(give the mesh in metres)",
        )
    return mesh


def _watertight(mesh: trimesh.Trimesh, path: Path) -> trimesh.Trimesh:
    """The mesh closed and outward-facing, repairing it if that is possible."""
    mesh = mesh.copy()
    mesh.merge_vertices()
    mesh.update_faces(mesh.nondegenerate_faces())
    mesh.remove_unreferenced_vertices()
    if not mesh.is_watertight:
        trimesh.repair.fill_holes(mesh)
    if not mesh.is_watertight:
        raise _fail("watertight", f"{path} is not closed and filling its holes did not close it")
    trimesh.repair.fix_normals(mesh)
    if not mesh.volume > 0:
        raise _fail("watertight", f"{path} encloses no volume ({mesh.volume:g} m³)")
    return mesh


def _digest(path: Path) -> str:
    settings = {
        "format": CACHE_FORMAT,
        "thresholds": USER_COACD_THRESHOLDS,
        "max_pieces": USER_MAX_PIECES,
        "seed": meshes.COACD_SEED,
        "mcts_iterations": meshes.COACD_MCTS_ITERATIONS,
        "resolution": meshes.COACD_RESOLUTION,
    }
    digest = hashlib.sha256(path.read_bytes())
    digest.update(json.dumps(settings, sort_keys=True).encode())
    return digest.hexdigest()


def _decompose(mesh: trimesh.Trimesh) -> meshes.Decomposition:
    errors = []
    for threshold in USER_COACD_THRESHOLDS:
        try:
            return meshes.decompose(mesh, threshold, USER_MAX_PIECES)
        except ValueError as error:
            errors.append(str(error))
    raise ValueError("collision check failed: " + "; ".join(errors))


def cached_decomposition(path: str | Path) -> Path:
    """Folder with the validated mesh and its convex pieces, computed once per file content."""
    path = Path(path)
    folder = cache_dir() / "meshes" / _digest(path)
    if (folder / _CACHE_FILE).is_file():
        return folder
    mesh = load_mesh(path)
    decomposition = _decompose(mesh)
    folder.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(dir=folder.parent, prefix=".staging-"))
    meshes.write_obj(mesh, staging / VISUAL_FILE)
    for index, piece in enumerate(decomposition.pieces):
        meshes.write_obj(piece, staging / collision_file(index))
    record = {
        "source": str(path),
        "pieces": len(decomposition.pieces),
        "coacd_threshold": decomposition.threshold,
        "pieces_union_volume_ratio": decomposition.volume_ratio,
    }
    (staging / _CACHE_FILE).write_text(json.dumps(record, indent=2) + "\n")
    try:
        staging.rename(folder)
    except OSError:  # another process cached the same mesh first; keep theirs
        shutil.rmtree(staging)
    return folder


def _measured_width(mesh: trimesh.Trimesh, grasp: np.ndarray) -> float:
    try:
        return meshes.width_at_grasp(mesh, grasp)
    except ValueError as error:
        raise _fail("grasp", str(error)) from error


def tool_from_mesh(
    path: str | Path,
    *,
    name: str,
    grasp: ArrayLike,
    tooltips: Mapping[str, ArrayLike],
    task_tooltips: Mapping[str, str],
    mass: float,
    handle_width: float | None = None,
    description: str = "",
    rgba: tuple[float, float, float, float] = DEFAULT_RGBA,
    register: bool = True,
    replace: bool = False,
) -> Tool:
    """Build a tool from a mesh file and (by default) register it.

    Args:
        path: OBJ, STL or PLY file, in metres, in the tool frame.
        name: registry name.
        grasp: pose of the tool frame in the TCP frame.
        tooltips: tooltip name → pose in the tool frame (convention: ``tools.frames``).
        task_tooltips: task → tooltip name, for each of ``hook``, ``sweep``, ``hammer``.
        mass: kg; the mesh is taken as uniformly dense.
        handle_width: how far apart the fingers stay (m); measured along the closing axis
            through the TCP when not given.
        description: one line.
        rgba: colour of the visual mesh.
        register: add the tool to the registry.
        replace: replace a different user tool registered under ``name``.
    """
    grasp = geometry.as_pose(grasp, "grasp")
    folder = cached_decomposition(path)
    mesh = meshes.read_obj(folder / VISUAL_FILE)
    pieces = int(json.loads((folder / _CACHE_FILE).read_text())["pieces"])
    mass_properties = meshes.mesh_mass_properties(mesh, mass / float(mesh.volume))
    tool = Tool(
        name=name,
        description=description or f"user tool from {Path(path).name}",
        role="user",
        visual_mesh=folder / VISUAL_FILE,
        collision_meshes=tuple(folder / collision_file(i) for i in range(pieces)),
        mass=mass_properties.mass,
        com=mass_properties.com,
        inertia=mass_properties.inertia,
        grasp=grasp,
        tooltips=tooltips,
        task_tooltips=task_tooltips,
        handle_width=_measured_width(mesh, grasp) if handle_width is None else handle_width,
        rgba=rgba,
    )
    return register_tool(tool, replace=replace) if register else tool
