"""Tool families: seeded populations of tools around each design, with exact ground truth.

A family is a design function of :mod:`tooltransfer_env.tools.designs` and a range for each of
its arguments (dimensions, proportions, the grasp's place on the handle, head and crank
angles), spanning what real objects of that kind measure; each range is centred on the
built-in tool, so the family's centre *is* that tool.  A member's grasp, tooltips and task
tooltips come out of the design function from its drawn arguments, so its true transforms
(:mod:`tooltransfer_env.tools.ground_truth`) are exact.

Member ``index`` of family ``name`` under ``seed`` is named ``<name>.s<seed>.<index>`` (e.g.
``mug.s0.7``) and is drawn from its own generator, ``numpy.random.default_rng((seed, index))``:
any process can rebuild one member from its name alone (:func:`register_named`, as the grid's
workers do) and get the same tool.  Its assets (visual mesh, CoACD pieces, ``tool.json``) are
built by :func:`~tooltransfer_env.tools.generate.generate_tool` into
``<cache>/families/<sha256 of the design's meshes, frames, CoACD settings and the generator's
package versions>/`` in the user cache (:mod:`tooltransfer_env.cache`).  A second build of
the same member only reads the folder.

>>> from tooltransfer_env.tools import families
>>> mugs = families.generate("mug", 3, seed=0)  # registered: mug.s0.0, mug.s0.1, mug.s0.2
"""

from __future__ import annotations

import dataclasses
import hashlib
import inspect
import json
import numbers
import shutil
import tempfile
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path

import numpy as np
from tqdm import tqdm

from tooltransfer_env.cache import cache_dir
from tooltransfer_env.tasks import TASKS
from tooltransfer_env.tools import designs, meshes, registry
from tooltransfer_env.tools.asset_check import installed_versions
from tooltransfer_env.tools.designs import ToolDesign
from tooltransfer_env.tools.generate import generate_tool
from tooltransfer_env.tools.metadata import METADATA_FILE, load_tool, read_metadata
from tooltransfer_env.tools.tool import Tool

CACHE_FORMAT = 1
"""Bumped when the folder layout changes, so older folders are not reused."""
COACD_RETRIES = ((0.5, 1), (0.5, 2), (0.25, 2))
"""CoACD retries (fraction of the design's threshold, multiple of its piece budget) when the
pieces miss the volume.

A member's shape differs from its design's centre, so the centre's settings may leave a
concavity filled: a wide mug's cavity needs a finer cut and, merged down to the centre's 20
pieces, still fills (union 1.19 of the volume); more pieces keep it open.
"""


@dataclasses.dataclass(frozen=True)
class Span:
    """The range ``[low, high]`` of one design argument, and where it comes from."""

    low: float
    high: float
    why: str


@dataclasses.dataclass(frozen=True)
class Family:
    """A design function and the spans its arguments are drawn from (uniformly)."""

    name: str
    design: Callable[..., ToolDesign]
    spans: Mapping[str, Span]
    tasks: tuple[str, ...] = TASKS
    """The tasks the family is meant for (its own demonstration must achieve them)."""

    def centre(self) -> dict[str, float]:
        """The design function's defaults: the built-in (or example) tool the family grows from."""
        parameters = inspect.signature(self.design).parameters
        return {name: float(parameters[name].default) for name in self.spans}

    def draw(self, rng: np.random.Generator) -> dict[str, float]:
        """One member's arguments, each uniform in its span (drawn in the spans' order)."""
        return {name: float(rng.uniform(s.low, s.high)) for name, s in self.spans.items()}


FAMILIES: dict[str, Family] = {
    family.name: family
    for family in (
        Family(
            "paintbrush",
            designs.paintbrush,
            {
                "handle_length": Span(0.135, 0.195, "flat brushes' handles are 13-20 cm"),
                "bristle_length": Span(0.045, 0.075, "a trade brush's bristles stand 4.5-7.5 cm"),
                "bristle_width": Span(0.02, 0.03, "flat brushes of 3/4 to 1 1/4 in"),
                "tip_half_thickness": Span(0.002, 0.004, "bristle blocks taper to 4-8 mm"),
                "grasp_height": Span(0.07, 0.11, "held anywhere mid-handle"),
            },
        ),
        Family(
            "hammer",
            designs.hammer,
            {
                "head_height": Span(0.254, 0.314, "claw hammers are 28-34 cm long"),
                "face_reach": Span(0.055, 0.069, "the face stands 5.5-7 cm from the handle"),
                "claw_sweep_deg": Span(45.0, 75.0, "curved claws turn through 45-75°"),
                "grasp_height": Span(0.05, 0.10, "held at the end or choked up 10 cm"),
            },
        ),
        Family(
            "spatula",
            designs.spatula,
            {
                "crank_deg": Span(10.0, 30.0, "turners' necks are cranked 10-30°"),
                "blade_length": Span(0.09, 0.13, "turner blades are 9-13 cm long"),
                "blade_width": Span(0.06, 0.09, "and 6-9 cm wide"),
                "grasp_height": Span(0.03, 0.07, "held on the 15 cm handle's lower half"),
            },
        ),
        Family(
            "mug",
            designs.mug,
            {
                "radius": Span(0.035, 0.045, "mugs are 7-9 cm across"),
                "height": Span(0.085, 0.115, "and 8.5-11.5 cm tall"),
                "loop_radius": Span(0.022, 0.030, "loop handles of 4.4-6 cm (a finger or two)"),
                "grasp_bend_deg": Span(30.0, 60.0, "the loop held anywhere on its upper bend"),
            },
        ),
        Family(
            "scrub-brush",
            designs.scrub_brush,
            {
                "length": Span(0.12, 0.18, "hand scrub-brushes are 12-18 cm long"),
                "width": Span(0.05, 0.07, "and 5-7 cm wide"),
                "back_height": Span(0.02, 0.03, "their wooden backs 2-3 cm thick"),
                "pad_depth": Span(0.015, 0.025, "bristles 1.5-2.5 cm long"),
                "grasp_inset": Span(0.02, 0.03, "held 2-3 cm from the end"),
            },
        ),
        Family(
            "wooden-spoon",
            designs.wooden_spoon,
            {
                "handle_length": Span(0.20, 0.28, "wooden spoons are 25-35 cm long"),
                "handle_radius": Span(0.006, 0.008, "handles 12-16 mm thick"),
                "bowl_half_width": Span(0.0195, 0.0255, "bowls 4-5 cm wide"),
                "bowl_half_length": Span(0.0275, 0.0375, "and 5.5-7.5 cm long"),
                "bowl_half_thickness": Span(0.006, 0.008, "solid bowls 12-16 mm thick"),
                "grasp_height": Span(0.06, 0.10, "held 6-10 cm up the handle"),
            },
        ),
        Family(
            "ruler",
            designs.ruler,
            {
                "length": Span(0.25, 0.35, "30 cm rulers and their neighbours"),
                "width": Span(0.025, 0.035, "wooden rulers are 2.5-3.5 cm wide"),
                "thickness": Span(0.003, 0.005, "and 3-5 mm thick"),
                "grasp_height": Span(0.04, 0.08, "held near the end"),
            },
        ),
    )
}
"""Every family by name: one per built-in tool and two improvised tools."""

REPLACEMENT_FAMILIES: tuple[str, ...] = ("mug", "scrub-brush", "wooden-spoon", "ruler")
"""Families the extended protocol transfers to: the replacement tools and improvised ones."""

MEMBER_NAME = registry.MEMBER_NAME
"""``<family>.s<seed>.<index>``: a member's name says how to rebuild it (reserved in the
registry: :func:`tooltransfer_env.tools.get` rebuilds a member asked for by name)."""
MAX_MEMBERS = 500
"""Most members :func:`generate` makes in one call.

Each new member costs a CoACD decomposition (seconds to a minute) and a tool folder in the
cache, and in the extended protocol a grid unit per source tool and task; a larger count is
far more likely a slip (a seed given as the count) than a plan.  Members of any index can still
be built one by one from their names."""


@dataclasses.dataclass(frozen=True)
class Member:
    """Which member of which family: parsed from, and printed as, a tool name."""

    family: str
    seed: int
    index: int

    @property
    def name(self) -> str:
        """The member's tool name."""
        return f"{self.family}.s{self.seed}.{self.index}"

    @classmethod
    def parse(cls, name: str) -> Member | None:
        """The member a tool name denotes, or ``None`` if it is no family member's name."""
        match = MEMBER_NAME.fullmatch(name)
        if match is None or match["family"] not in FAMILIES:
            return None
        return cls(match["family"], int(match["seed"]), int(match["index"]))


def family_of(tool_name: str) -> str | None:
    """The family a tool belongs to: its own for a member, itself for a built-in tool."""
    member = Member.parse(tool_name)
    if member is not None:
        return member.family
    return tool_name if tool_name in FAMILIES else None


def member_design(member: Member) -> ToolDesign:
    """The design of ``member``, its arguments drawn from ``default_rng((seed, index))``."""
    family = FAMILIES[member.family]
    arguments = family.draw(np.random.default_rng((member.seed, member.index)))
    design = family.design(**arguments)
    shown = ", ".join(f"{key}={value:.4g}" for key, value in arguments.items())
    return dataclasses.replace(
        design, name=member.name, description=f"{member.family} family member ({shown})"
    )


def design_digest(design: ToolDesign) -> str:
    """sha256 of everything that goes into a design's tool folder (and the versions making it)."""
    digest = hashlib.sha256()
    for part in design.parts:
        digest.update(np.ascontiguousarray(part.mesh.vertices, dtype=np.float64).tobytes())
        digest.update(np.ascontiguousarray(part.mesh.faces, dtype=np.int64).tobytes())
        digest.update(f"{part.density!r} {part.material}".encode())
    frames = {
        "format": CACHE_FORMAT,
        "name": design.name,
        "description": design.description,
        "role": design.role,
        "grasp": np.asarray(design.grasp).tolist(),
        "tooltips": {key: np.asarray(pose).tolist() for key, pose in design.tooltips.items()},
        "task_tooltips": dict(design.task_tooltips),
        "coacd": [
            design.coacd_threshold,
            design.coacd_max_pieces,
            meshes.COACD_SEED,
            meshes.COACD_MCTS_ITERATIONS,
            meshes.COACD_RESOLUTION,
        ],
        "rgba": list(design.rgba),
        "versions": installed_versions(),
    }
    digest.update(json.dumps(frames, sort_keys=True).encode())
    return digest.hexdigest()


def tool_folder(design: ToolDesign) -> Path:
    """The cached tool folder of ``design``, built (CoACD and all) if it is not there yet."""
    folder = cache_dir() / "families" / design_digest(design)
    if (folder / METADATA_FILE).is_file():
        return folder
    folder.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(dir=folder.parent, prefix=".staging-"))
    errors = []
    for fraction, budget in ((1.0, 1), *COACD_RETRIES):
        settings = dataclasses.replace(
            design,
            coacd_threshold=design.coacd_threshold * fraction,
            coacd_max_pieces=design.coacd_max_pieces * budget,
        )
        try:
            generate_tool(settings, staging)
            break
        except ValueError as error:  # the pieces' union missed the volume: cut finer
            errors.append(str(error))
    else:
        shutil.rmtree(staging, ignore_errors=True)
        raise ValueError(f"{design.name}: collision check failed: " + "; ".join(errors))
    try:
        (staging / design.name).rename(folder)
    except OSError:  # another process built the same member first; keep theirs
        pass
    shutil.rmtree(staging, ignore_errors=True)
    return folder


def as_generated(design: ToolDesign, folder: Path) -> ToolDesign:
    """``design`` with the CoACD settings that made ``folder`` (after any retry), to check it."""
    generation = read_metadata(folder)["generation"]
    return dataclasses.replace(
        design,
        coacd_threshold=generation["coacd_threshold"],
        coacd_max_pieces=generation["coacd_max_pieces"],
    )


def member_tool(member: Member) -> Tool:
    """The registered tool of ``member`` (built from the cache, or generated and cached)."""
    if member.name in registry.names():
        return registry.get(member.name)
    return registry.register_member(load_tool(tool_folder(member_design(member))))


def check_family(name: str) -> str:
    """``name`` if it is a family's; else ``ValueError`` listing the families."""
    if name not in FAMILIES:
        raise ValueError(f"unknown tool family {name!r}; valid families: {', '.join(FAMILIES)}")
    return name


def _integer(value: object) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def generate(name: str, n: int, seed: int) -> list[Tool]:
    """Members ``0 .. n-1`` of family ``name`` under ``seed``, registered under their names.

    Raises:
        ValueError: an unknown family (listing the families), ``n`` not an integer in
            ``1 .. MAX_MEMBERS`` or ``seed`` not an integer >= 0 (``bool`` is no integer here).
    """
    check_family(name)
    if not _integer(n) or not 1 <= n <= MAX_MEMBERS:
        raise ValueError(f"n (how many members) must be an integer in 1..{MAX_MEMBERS}; got {n!r}")
    if not _integer(seed) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0; got {seed!r}")
    n, seed = int(n), int(seed)
    members = [Member(name, seed, index) for index in range(n)]
    return [member_tool(m) for m in tqdm(members, desc=f"{name} family", leave=False)]


def register_named(tool_names: Iterable[str]) -> None:
    """Register every family member among ``tool_names`` (other names are left alone).

    A worker process calls this with the tools of its unit: a member's name is all it needs.
    """
    for tool_name in tool_names:
        member = Member.parse(tool_name)
        if member is not None:
            member_tool(member)
