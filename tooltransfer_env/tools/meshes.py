"""The mesh pipeline: solid parts, watertight unions, mass properties, CoACD pieces, OBJ files.

Built-in tools are unions of solid primitive parts, each with the density of its material
(a hammer's steel head and wooden handle), so the centre of mass and inertia follow the real
mass distribution.  Collision geometry is the convex decomposition by CoACD (seeded, so a
rerun gives the same pieces), because MuJoCo collides mesh geoms through their convex hulls.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Sequence
from pathlib import Path

import coacd
import numpy as np
import trimesh

from tooltransfer_env import geometry

# CoACD logs every search step at "info"; keep its output to real problems.
coacd.set_log_level("error")
# trimesh warns on every union about "not watertight" intermediate results it then fixes.
logging.getLogger("trimesh").setLevel(logging.ERROR)

BOOLEAN_ENGINE = "manifold"
COACD_SEED = 0
# Fewer MCTS iterations and a coarser concavity sampling than CoACD's defaults (150, 2000):
# for these primitive-built meshes the pieces are as good and the run is about twice as fast.
COACD_MCTS_ITERATIONS = 100
COACD_RESOLUTION = 1000
VOLUME_TOLERANCE = 0.15
OBJ_DIGITS = 9


@dataclasses.dataclass(frozen=True)
class Part:
    """One solid piece of a tool: a watertight mesh and the density of its material (kg/m³)."""

    mesh: trimesh.Trimesh
    density: float
    material: str


@dataclasses.dataclass(frozen=True)
class MassProperties:
    """Mass (kg), centre of mass (m) and inertia about the centre of mass (kg m²)."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray


@dataclasses.dataclass(frozen=True)
class Decomposition:
    """CoACD pieces of a mesh and how well their union matches the mesh's volume."""

    pieces: tuple[trimesh.Trimesh, ...]
    threshold: float
    volume_ratio: float


def union(meshes: Sequence[trimesh.Trimesh]) -> trimesh.Trimesh:
    """Watertight boolean union (manifold3d) of watertight meshes."""
    if len(meshes) == 1:
        return meshes[0].copy()
    return trimesh.boolean.union(list(meshes), engine=BOOLEAN_ENGINE)


def difference(mesh: trimesh.Trimesh, cutters: Sequence[trimesh.Trimesh]) -> trimesh.Trimesh:
    """``mesh`` minus every cutter (manifold3d)."""
    return trimesh.boolean.difference([mesh, *cutters], engine=BOOLEAN_ENGINE)


def solid_of(parts: Sequence[Part]) -> trimesh.Trimesh:
    """The tool's visual mesh: the union of its parts, checked watertight."""
    mesh = union([part.mesh for part in parts])
    if not mesh.is_watertight or mesh.volume <= 0:
        raise ValueError("the union of the tool's parts is not a watertight solid")
    return mesh


def _inertia_about(mass: float, inertia: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """Parallel-axis theorem: inertia about a point ``offset`` away from the centre of mass."""
    return inertia + mass * (np.dot(offset, offset) * np.eye(3) - np.outer(offset, offset))


def combine(items: Sequence[MassProperties]) -> MassProperties:
    """Mass properties of several bodies taken together."""
    mass = sum(item.mass for item in items)
    com = sum(item.mass * item.com for item in items) / mass
    inertia = sum(_inertia_about(item.mass, item.inertia, item.com - com) for item in items)
    return MassProperties(mass=float(mass), com=np.asarray(com), inertia=np.asarray(inertia))


def mesh_mass_properties(mesh: trimesh.Trimesh, density: float) -> MassProperties:
    """Mass properties of a uniform solid mesh."""
    solid = mesh.copy()
    solid.density = density
    return MassProperties(
        mass=float(solid.mass),
        com=np.array(solid.center_mass),
        inertia=np.array(solid.moment_inertia),
    )


def parts_mass_properties(parts: Sequence[Part]) -> MassProperties:
    """Mass properties of a multi-material tool.

    Parts may overlap (a handle enters the hammer's eye); each part counts only where no
    earlier part already is, so the overlap is not counted twice.
    """
    items = []
    for index, part in enumerate(parts):
        mesh = part.mesh
        if index > 0:
            mesh = difference(mesh, [union([p.mesh for p in parts[:index]])])
        if mesh.volume > 0:
            items.append(mesh_mass_properties(mesh, part.density))
    return combine(items)


def union_volume(pieces: Sequence[trimesh.Trimesh]) -> float:
    """Volume (m³) of the union of convex pieces (they overlap where CoACD's hulls meet)."""
    return float(union([piece for piece in pieces]).volume)


def decompose(mesh: trimesh.Trimesh, threshold: float, max_pieces: int) -> Decomposition:
    """Convex decomposition with CoACD at a concavity ``threshold`` (seeded, deterministic).

    CoACD merges pieces down to ``max_pieces`` (each piece is a MuJoCo mesh geom, and
    contacts cost time).  Raises ``ValueError`` if the union of the pieces misses the mesh's
    volume by more than ``VOLUME_TOLERANCE``: then the threshold or budget does not suit
    this mesh.
    """
    result = coacd.run_coacd(
        coacd.Mesh(np.asarray(mesh.vertices), np.asarray(mesh.faces)),
        threshold=threshold,
        max_convex_hull=max_pieces,
        preprocess_mode="off" if mesh.is_watertight else "auto",
        mcts_iterations=COACD_MCTS_ITERATIONS,
        resolution=COACD_RESOLUTION,
        seed=COACD_SEED,
    )
    pieces = tuple(trimesh.Trimesh(vertices, faces).convex_hull for vertices, faces in result)
    ratio = union_volume(pieces) / float(mesh.volume)
    if abs(ratio - 1.0) > VOLUME_TOLERANCE:
        raise ValueError(
            f"CoACD at threshold {threshold}: pieces' union volume is {ratio:.3f} of the "
            f"mesh volume (allowed 1 ± {VOLUME_TOLERANCE}) with at most {max_pieces} pieces; "
            "use a smaller threshold or allow more pieces"
        )
    return Decomposition(pieces=pieces, threshold=threshold, volume_ratio=ratio)


def line_hits(mesh: trimesh.Trimesh, origin: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Parameters ``t`` where the line ``origin + t·direction`` crosses the mesh's triangles.

    Möller–Trumbore over all triangles at once (no spatial index needed for tool meshes).
    """
    a, b, c = (mesh.triangles[:, i] for i in range(3))
    edge1, edge2 = b - a, c - a
    p = np.cross(direction, edge2)
    det = np.einsum("ij,ij->i", edge1, p)
    ok = np.abs(det) > 1e-15
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = origin - a
    u = np.einsum("ij,ij->i", s, p) * inv
    q = np.cross(s, edge1)
    v = (q @ direction) * inv
    t = np.einsum("ij,ij->i", edge2, q) * inv
    inside = ok & (u >= 0) & (v >= 0) & (u + v <= 1)
    return t[inside]


def width_at_grasp(mesh: trimesh.Trimesh, grasp: np.ndarray) -> float:
    """Width (m) of the material around the TCP along the finger-closing axis.

    That is where the pads land, so it is how far apart the fingers stay.  ``grasp`` is the
    tool frame's pose in the TCP frame; raises ``ValueError`` if the TCP is not inside the mesh.
    """
    tcp_in_tool = geometry.inverse(grasp)
    closing = geometry.rotate(tcp_in_tool[3:], [0.0, 1.0, 0.0])
    hits = line_hits(mesh, tcp_in_tool[:3], closing)
    before, after = hits[hits <= 0.0], hits[hits > 0.0]
    if before.size == 0 or after.size == 0:
        raise ValueError("the TCP is not inside the mesh: the fingers would close on nothing")
    return float(after.min() - before.max())


def write_obj(mesh: trimesh.Trimesh, path: Path) -> None:
    """Write a triangle mesh as a minimal OBJ with fixed precision (byte-stable reruns)."""
    lines = [
        f"v {x:.{OBJ_DIGITS}f} {y:.{OBJ_DIGITS}f} {z:.{OBJ_DIGITS}f}" for x, y, z in mesh.vertices
    ]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in mesh.faces]
    path.write_text("\n".join(lines) + "\n")


def read_obj(path: Path) -> trimesh.Trimesh:
    """Read an OBJ written by :func:`write_obj`, keeping vertex order and count."""
    return trimesh.load(path, file_type="obj", process=False, force="mesh")
