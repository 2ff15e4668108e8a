"""Whether the committed tool assets are what the generator makes: exactly, or by invariants.

The committed meshes and CoACD pieces (``models/tools/<name>/``) are the benchmark's data, but
their exact vertices depend on the generator's dependencies: a manifold3d or trimesh release may
triangulate the same solid differently (a vertex more or less) and CoACD's pieces may move by
micrometres.  So each ``tool.json`` records the versions that made it (``generation.versions``,
the packages of :data:`GENERATOR_PACKAGES`), and a check is

- **exact** when the installed versions are the recorded ones: every vertex, face and number
  must be reproduced;
- **by invariants** under any other versions: the differences are listed, and what the benchmark
  relies on must still hold: the visual mesh is a watertight solid that coincides with the
  design's (their symmetric difference has no volume), every collision piece is convex and
  their union matches the visual volume, mass properties and handle width are the design's,
  and each tooltip sits on the surface with its +z pointing out of the material.

Design data that no dependency changes (grasp, tooltips, task tooltips, CoACD settings, ...)
must equal the design's in either case; a mismatch means the assets were not regenerated after
a design change.  A check never passes silently: :attr:`ToolCheck.exact` says which kind it was.
"""

from __future__ import annotations

import dataclasses
import importlib.metadata
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from tooltransfer_env import geometry
from tooltransfer_env.tools import meshes
from tooltransfer_env.tools.designs import ToolDesign
from tooltransfer_env.tools.metadata import METADATA_FILE, collision_file, read_metadata

GENERATOR_PACKAGES = ("trimesh", "manifold3d", "coacd", "numpy", "scipy")
"""The packages whose releases can change the generated files (booleans, hulls, CoACD, floats)."""

NOT_INSTALLED = "not installed"
VERTEX_TOLERANCE = 1e-7  # m; exact comparison (the OBJ files carry 9 decimals)
EXACT_RTOL = 1e-9  # exact comparison of the numbers in tool.json
SOLID_TOLERANCE = 1e-6  # invariant: symmetric difference with the design's solid ÷ its volume
MASS_RTOL = 1e-6  # invariant: mass, centre of mass and inertia against the design's
LENGTH_TOLERANCE = 1e-6  # m; invariant: handle width, a tooltip's distance from the surface
TOOLTIP_PROBE = 1e-4  # m; points this far either side of a tooltip must be inside / outside
# Two generic directions for the inside test (a ray along an axis would run through edges).
_PROBE_DIRECTIONS = np.array([[0.5773, 0.3123, 0.7547], [-0.2672, 0.8018, -0.5345]])


def installed_versions(packages: Sequence[str] = GENERATOR_PACKAGES) -> dict[str, str]:
    """The installed version of each package (``"not installed"`` where it is missing)."""
    versions = {}
    for package in packages:
        try:
            versions[package] = importlib.metadata.version(package)
        except importlib.metadata.PackageNotFoundError:
            versions[package] = NOT_INSTALLED
    return versions


@dataclasses.dataclass(frozen=True)
class VersionDifference:
    """A generator dependency installed at another version than the one that made the files."""

    package: str
    recorded: str
    installed: str

    def __str__(self) -> str:
        return f"{self.package} {self.installed} (recorded {self.recorded})"


def version_differences(metadata: Mapping[str, Any]) -> tuple[VersionDifference, ...]:
    """Where the installed versions differ from those recorded in a tool's metadata."""
    recorded = metadata.get("generation", {}).get("versions")
    if not recorded:
        return (VersionDifference("generator versions", "none", "unknown"),)
    installed = installed_versions(tuple(recorded))
    return tuple(
        VersionDifference(package, version, installed[package])
        for package, version in recorded.items()
        if installed[package] != version
    )


def pinned_requirements(metadata: Mapping[str, Any]) -> str:
    """The recorded versions as pip requirements (``trimesh==5.2.5 ...``), to reproduce them."""
    recorded = metadata.get("generation", {}).get("versions", {})
    return " ".join(f"{package}=={version}" for package, version in recorded.items())


@dataclasses.dataclass(frozen=True)
class ToolCheck:
    """The outcome of checking one tool's committed assets."""

    name: str
    version_differences: tuple[VersionDifference, ...]
    differences: tuple[str, ...]
    """How the regenerated assets differ from the committed ones."""
    violations: tuple[str, ...]
    """Broken invariants or design data: a failure under any versions."""
    reproduce_with: str
    """The pip requirements that install the recorded versions."""

    @property
    def exact(self) -> bool:
        """Whether the installed versions are the recorded ones, so the comparison was exact."""
        return not self.version_differences

    @property
    def passed(self) -> bool:
        """Invariants hold, and under the recorded versions nothing differs."""
        return not self.violations and not (self.exact and self.differences)

    def verdict(self) -> str:
        """One line: what was compared and how it came out."""
        if self.violations:
            return f"{self.name}: FAILED, {len(self.violations)} invariant(s) broken"
        if self.exact:
            if self.differences:
                return f"{self.name}: FAILED, differs from the committed files (recorded versions)"
            return f"{self.name}: reproduced exactly (installed versions are the recorded ones)"
        return (
            f"{self.name}: invariants hold; NOT compared exactly, because "
            f"{', '.join(map(str, self.version_differences))}; "
            f"{len(self.differences)} difference(s)"
        )

    def report(self) -> str:
        """The verdict, then every violation and difference on its own line."""
        lines = [self.verdict()]
        lines += [f"  broken: {violation}" for violation in self.violations]
        lines += [f"  differs: {difference}" for difference in self.differences]
        if not self.exact:
            lines.append(f"  to compare exactly: pip install {self.reproduce_with}")
        return "\n".join(lines)


def _close(a: Any, b: Any, rtol: float, atol: float) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and bool(np.allclose(a, b, rtol=rtol, atol=atol))


def design_violations(metadata: Mapping[str, Any], design: ToolDesign) -> list[str]:
    """The metadata that comes straight from the design (no dependency changes it) differs."""
    generation = metadata["generation"]
    expected = {
        "name": (metadata["name"], design.name),
        "role": (metadata["role"], design.role),
        "description": (metadata["description"], design.description),
        "task_tooltips": (metadata["task_tooltips"], dict(design.task_tooltips)),
        "tooltip names": (sorted(metadata["tooltips"]), sorted(design.tooltips)),
        "materials": (
            generation["materials"],
            {part.material: part.density for part in design.parts},
        ),
        "coacd_threshold": (generation["coacd_threshold"], design.coacd_threshold),
        "coacd_max_pieces": (generation["coacd_max_pieces"], design.coacd_max_pieces),
        "coacd_seed": (generation["coacd_seed"], meshes.COACD_SEED),
        "coacd_mcts_iterations": (
            generation["coacd_mcts_iterations"],
            meshes.COACD_MCTS_ITERATIONS,
        ),
        "coacd_resolution": (generation["coacd_resolution"], meshes.COACD_RESOLUTION),
    }
    violations = [
        f"{key} is {found!r} in {METADATA_FILE}, the design says {wanted!r}"
        for key, (found, wanted) in expected.items()
        if found != wanted
    ]
    poses = {"grasp": (metadata["grasp"], design.grasp), "rgba": (metadata["rgba"], design.rgba)}
    for name in set(metadata["tooltips"]) & set(design.tooltips):
        poses[f"tooltip {name}"] = (metadata["tooltips"][name], design.tooltips[name])
    violations += [
        f"{key} is {np.round(found, 9).tolist()} in {METADATA_FILE}, the design says "
        f"{np.round(wanted, 9).tolist()}"
        for key, (found, wanted) in poses.items()
        if not _close(found, wanted, rtol=0.0, atol=1e-12)
    ]
    return violations


def _inside(mesh: trimesh.Trimesh, point: np.ndarray) -> bool | None:
    """Whether ``point`` is inside the closed ``mesh`` by ray parity; None if the rays disagree."""
    votes = set()
    for direction in _PROBE_DIRECTIONS:
        hits = meshes.line_hits(mesh, point, direction / np.linalg.norm(direction))
        votes |= {bool(np.sum(hits > 0) % 2), bool(np.sum(hits < 0) % 2)}
    return votes.pop() if len(votes) == 1 else None


def _tooltip_violations(visual: trimesh.Trimesh, tooltips: Mapping[str, Any]) -> list[str]:
    violations = []
    for name, pose in tooltips.items():
        pose = np.asarray(pose, dtype=float)
        z_axis = geometry.rotate(pose[3:], [0.0, 0.0, 1.0])
        hits = meshes.line_hits(visual, pose[:3], z_axis)
        distance = float(np.abs(hits).min()) if hits.size else np.inf
        if distance > LENGTH_TOLERANCE:
            violations.append(
                f"tooltip {name} is {distance:.3g} m from the visual surface along its z axis "
                f"(allowed {LENGTH_TOLERANCE:g} m)"
            )
            continue
        below = _inside(visual, pose[:3] - TOOLTIP_PROBE * z_axis)
        above = _inside(visual, pose[:3] + TOOLTIP_PROBE * z_axis)
        if below is not True or above is not False:
            violations.append(
                f"tooltip {name}: +z does not point out of the material (a point "
                f"{TOOLTIP_PROBE:g} m below it is inside: {below}, above it: {above})"
            )
    return violations


def invariant_violations(
    folder: Path, solid: trimesh.Trimesh, properties: meshes.MassProperties
) -> list[str]:
    """What the benchmark relies on and a tool folder breaks, under whatever versions made it.

    ``solid`` and ``properties`` are the design's visual solid and mass properties as the
    installed versions compute them.
    """
    metadata = read_metadata(folder)
    generation = metadata["generation"]
    visual = meshes.read_obj(folder / metadata["visual_mesh"])
    if not (visual.is_watertight and visual.volume > 0):
        return ["the visual mesh is not a watertight solid"]
    violations = []
    apart = sum(
        float(meshes.difference(a, [b]).volume) for a, b in ((visual, solid), (solid, visual))
    )
    if apart > SOLID_TOLERANCE * solid.volume:
        violations.append(
            f"the visual mesh and the design's solid differ by {apart:.3g} m³ "
            f"({apart / solid.volume:.2%} of its volume; allowed {SOLID_TOLERANCE:g})"
        )
    if not _close(generation["visual_volume"], visual.volume, rtol=MASS_RTOL, atol=0.0):
        violations.append(
            f"recorded visual_volume {generation['visual_volume']:.6g} m³ is not the "
            f"visual mesh's {visual.volume:.6g} m³"
        )
    for key, found, wanted, atol in (
        ("mass", metadata["mass"], properties.mass, 0.0),
        ("com", metadata["com"], properties.com, 1e-9),
        ("inertia", metadata["inertia"], properties.inertia, 1e-12),
    ):
        if not _close(found, wanted, rtol=MASS_RTOL, atol=atol):
            violations.append(f"{key} in {METADATA_FILE} is not the design's ({wanted})")
    width = meshes.width_at_grasp(visual, np.asarray(metadata["grasp"], dtype=float))
    if abs(metadata["handle_width"] - width) > LENGTH_TOLERANCE:
        violations.append(
            f"handle_width {metadata['handle_width']:.6f} m is not the visual mesh's {width:.6f} m"
        )
    names = metadata["collision_meshes"]
    if not 1 <= len(names) <= generation["coacd_max_pieces"]:
        violations.append(
            f"{len(names)} collision pieces; allowed 1 to {generation['coacd_max_pieces']}"
        )
    if names != [collision_file(i) for i in range(len(names))]:
        violations.append(f"collision_meshes {names} are not collision_0.obj, collision_1.obj, ...")
    pieces = [meshes.read_obj(folder / name) for name in names]
    violations += [
        f"{name} is not a closed convex piece"
        for name, piece in zip(names, pieces, strict=True)
        if not (piece.is_watertight and piece.is_convex)
    ]
    if pieces:
        ratio = meshes.union_volume(pieces) / float(visual.volume)
        if abs(ratio - 1.0) > meshes.VOLUME_TOLERANCE:
            violations.append(
                f"the collision pieces' union is {ratio:.3f} of the visual volume "
                f"(allowed 1 ± {meshes.VOLUME_TOLERANCE})"
            )
        # Equal to the recorded ratio only under the recorded versions: manifold3d releases
        # compute the union of the same pieces to within about 5e-5 (design_differences).
    return violations + _tooltip_violations(visual, metadata["tooltips"])


def _mesh_difference(name: str, old: trimesh.Trimesh, new: trimesh.Trimesh) -> str | None:
    if old.vertices.shape != new.vertices.shape or old.faces.shape != new.faces.shape:
        return (
            f"{name}: {len(old.vertices)} vertices / {len(old.faces)} faces committed, "
            f"{len(new.vertices)} / {len(new.faces)} regenerated"
        )
    offset = float(np.abs(np.asarray(new.vertices) - np.asarray(old.vertices)).max(initial=0.0))
    if offset > VERTEX_TOLERANCE:
        return f"{name}: vertices moved by up to {offset:.3g} m"
    if not np.array_equal(old.faces, new.faces):
        return f"{name}: same vertices, different faces"
    return None


def _value_differences(old: Any, new: Any, where: str) -> list[str]:
    """Differences between two parsed ``tool.json`` values (``versions`` are not compared)."""
    if isinstance(old, dict) and isinstance(new, dict):
        keys = sorted((set(old) | set(new)) - {"versions"})
        return [
            difference
            for key in keys
            for difference in _value_differences(old.get(key), new.get(key), f"{where}.{key}")
        ]
    if isinstance(old, list) and isinstance(new, list) and len(old) == len(new):
        return [
            difference
            for index, (a, b) in enumerate(zip(old, new, strict=True))
            for difference in _value_differences(a, b, f"{where}[{index}]")
        ]
    if isinstance(old, float) and isinstance(new, float):
        return (
            [] if _close(old, new, rtol=EXACT_RTOL, atol=1e-15) else [f"{where}: {old!r} → {new!r}"]
        )
    return [] if old == new else [f"{where}: {old!r} → {new!r}"]


def file_differences(committed: Path, regenerated: Path) -> list[str]:
    """How a regenerated tool folder differs from the committed one (exact comparison)."""
    old_files = sorted(path.name for path in committed.iterdir())
    new_files = sorted(path.name for path in regenerated.iterdir())
    differences = []
    if old_files != new_files:
        differences.append(f"files: {old_files} committed, {new_files} regenerated")
    for name in sorted(set(old_files) & set(new_files)):
        if name.endswith(".obj"):
            old, new = meshes.read_obj(committed / name), meshes.read_obj(regenerated / name)
            differences += filter(None, [_mesh_difference(name, old, new)])
    differences += _value_differences(
        read_metadata(committed), read_metadata(regenerated), METADATA_FILE
    )
    return differences


def design_differences(
    folder: Path, solid: trimesh.Trimesh, properties: meshes.MassProperties
) -> list[str]:
    """How a tool folder differs from what the installed versions make of its design.

    This is the exact comparison that needs no CoACD: the visual mesh, mass properties, handle
    width and the pieces' union volume (new pieces need a full regeneration,
    :func:`file_differences`).
    """
    metadata = read_metadata(folder)
    generation = metadata["generation"]
    visual = meshes.read_obj(folder / metadata["visual_mesh"])
    differences = list(filter(None, [_mesh_difference(metadata["visual_mesh"], visual, solid)]))
    width = meshes.width_at_grasp(solid, np.asarray(metadata["grasp"], dtype=float))
    pieces = [meshes.read_obj(folder / name) for name in metadata["collision_meshes"]]
    ratio = meshes.union_volume(pieces) / float(visual.volume) if pieces else np.nan
    # The pieces' union (rtol 1e-6) was measured before the OBJ files rounded them to 1e-9 m.
    for key, found, wanted, rtol in (
        ("mass", metadata["mass"], properties.mass, EXACT_RTOL),
        ("com", metadata["com"], properties.com, EXACT_RTOL),
        ("inertia", metadata["inertia"], properties.inertia, EXACT_RTOL),
        ("handle_width", metadata["handle_width"], width, EXACT_RTOL),
        ("generation.visual_volume", generation["visual_volume"], solid.volume, EXACT_RTOL),
        (
            "generation.pieces_union_volume_ratio",
            generation["pieces_union_volume_ratio"],
            ratio,
            1e-6,
        ),
    ):
        if not _close(found, wanted, rtol=rtol, atol=1e-15):
            offset = np.abs(np.asarray(found, dtype=float) - np.asarray(wanted, dtype=float))
            differences.append(
                f"{METADATA_FILE} {key}: made now it differs by up to {offset.max():.3g} "
                f"(largest committed value {np.abs(found).max():.3g})"
            )
    return differences


def check_tool(design: ToolDesign, committed: Path, regenerated: Path | None = None) -> ToolCheck:
    """Check a committed tool folder against its design, and against a regeneration if given.

    Without ``regenerated`` (no CoACD run) the comparison covers the visual mesh and the
    numbers computed from the design; with it, every file.
    """
    metadata = read_metadata(committed)
    solid = meshes.solid_of(design.parts)
    properties = meshes.parts_mass_properties(design.parts)
    violations = design_violations(metadata, design)
    violations += invariant_violations(committed, solid, properties)
    if regenerated is None:
        differences = design_differences(committed, solid, properties)
    else:
        violations += [
            f"regenerated: {violation}"
            for violation in invariant_violations(regenerated, solid, properties)
        ]
        differences = file_differences(committed, regenerated)
    return ToolCheck(
        name=design.name,
        version_differences=version_differences(metadata),
        differences=tuple(differences),
        violations=tuple(violations),
        reproduce_with=pinned_requirements(metadata),
    )
