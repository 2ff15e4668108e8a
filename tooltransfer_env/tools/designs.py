"""The five built-in tools as designs: solid parts at real sizes, grasp and tooltip frames.

Frames follow :mod:`tooltransfer_env.tools.frames`.  Each tool is used the way a person uses
that object for each task (paper Fig. 2 and 11: the robot hooks and sweeps with the
paintbrush's bristle end and hammers with its base).  One working end serves several tasks
where real use does (the brush's bristle end, the turner's blade front, the mug's base); a
flat end's two faces are separate tooltips, because in these scenes a sweep with the hand
leading (the hook face) swept only 0.70-0.80 of the pom-poms:

===========  ======  ===========================  ==========================================
tool         task    part used (tooltip)          why
===========  ======  ===========================  ==========================================
paintbrush   hook    bristles, near face          the working end (Fig. 2); the face on the
                                                  hand's side drags the box back
paintbrush   sweep   bristles, far face           the bristle end sweeps (Fig. 11), its far
                                                  face leading; the near face, hand leading,
                                                  swept 0.80 of the pom-poms (seeds 0-4)
paintbrush   hammer  butt of the handle           Fig. 11: its base hammers; the hard end
hammer       hook    claw tip                     the claw is the hammer's hook (nail puller)
hammer       sweep   head side (cheek)            the widest flat face, 11 cm along the head
hammer       hammer  face                         what a hammer strikes with
spatula      hook    blade tip (top face)         a turner's blade reaches over and pulls
                                                  like a hoe
spatula      sweep   blade edge (underside)       the front of the blade pushes like a
                                                  scraper, underside leading; the top face,
                                                  hand leading, swept 0.70 (seeds 0-4)
spatula      hammer  blade underside              pressing flat is a turner's job (a burger)
mug          hook    rim (lip opposite handle)    the lip catches behind the box like a scoop
mug          sweep   bottom, near its edge        a bottom-first stroke: the flat 8 cm base
                                                  pushes like a scraper's blade, its edge
                                                  skimming the box top; the base then both
                                                  sweeps and knocks, as the turner's
                                                  underside does (the side wall swept too)
mug          hammer  bottom                       the flat, hard base is what people knock
                                                  with
scrub-brush  hook    back (near the free end)     the flat wooden back pulls; it faces the
                                                  hand, which stays on the robot's side
scrub-brush  sweep   bristles (near the end)      a brush sweeps with its bristles
scrub-brush  hammer  end face of the free end     held at one end like a stick, its hard far
                                                  end strikes; the hand covers the back, and
                                                  the bristles would only squash
===========  ======  ===========================  ==========================================

**Grasps.**  Every tool is held by its handle in the fingers' closing direction, as a person
would hand it to the robot, and every handle fits the 85 mm stroke of the Robotiq-2F-85-like
gripper: the paintbrush mid-handle across its 19 mm width, the hammer 7.5 cm from the butt, the
spatula 5 cm from the butt across its 24 mm handle.  The paper's replacement tools were handed
over "already grasping", so their grasps are a choice: the mug by its loop handle at the upper
outer bend (13 mm tube), the way a person holds a mug; the scrub-brush across its 6 cm width
at one end, the free end working, as a hand holds a brush with no handle.

**Approach axis (paper Eq. 13 ray).**  A handle is gripped from the side, so the approach
axis runs across the handle and the working tooltips lie 8-21 cm off it: paintbrush bristles
15 cm (butt 9 cm), hammer 17-18 cm, spatula 17-21 cm, mug rim 9 cm (its bottom 0.8 cm and
the bottom's edge 1.1 cm: on the axis), scrub-brush 5-8 cm.

Sizes follow the real objects: a 25 cm paintbrush with a flat bristle block, a 30 cm claw
hammer (steel head, hickory handle), a 28 cm nylon turner with a cranked neck, a 10 cm mug
8 cm across with a loop handle, and a 15 × 6 cm wooden scrub-brush with a bristle pad.  Part
densities are those of the materials (bristle blocks and pads count their air gaps), which
gives real masses: 0.053, 0.48, 0.065, 0.32 and 0.16 kg.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Callable, Sequence

import numpy as np
import trimesh

from tooltransfer_env.tools import meshes
from tooltransfer_env.tools.frames import frame_pose, grasp_pose
from tooltransfer_env.tools.meshes import Part, difference

# Densities (kg/m³).
WOOD = 700.0  # beech / hickory handles
LIGHT_WOOD = 500.0  # a scrub-brush's back
STEEL = 7850.0
NYLON = 1150.0
SHEET_METAL_FERRULE = 2000.0  # thin ferrule sheet around a wooden plug
CERAMIC = 2000.0  # stoneware
PACKED_BRISTLES = 700.0  # paintbrush bristles, tightly bound
BRISTLE_PAD = 350.0  # scrub-brush tufts with air between them

ROUND_SECTIONS = 24
MUG_SECTIONS = 32


@dataclasses.dataclass(frozen=True)
class ToolDesign:
    """Everything the generator needs to build one tool's assets."""

    name: str
    description: str
    role: str
    parts: tuple[Part, ...]
    grasp: np.ndarray
    tooltips: dict[str, np.ndarray]
    task_tooltips: dict[str, str]
    coacd_threshold: float
    coacd_max_pieces: int
    rgba: tuple[float, float, float, float]


def _box(extents: Sequence[float], centre: Sequence[float], rotation: np.ndarray | None = None):
    transform = np.eye(4)
    if rotation is not None:
        transform[:3, :3] = rotation
    transform[:3, 3] = centre
    return trimesh.creation.box(extents=extents, transform=transform)


def _rod(radius_x: float, radius_y: float, z0: float, z1: float) -> trimesh.Trimesh:
    """Elliptic cylinder along +z from ``z0`` to ``z1`` (handles are oval, not round)."""
    rod = trimesh.creation.cylinder(radius=1.0, height=z1 - z0, sections=ROUND_SECTIONS)
    rod.apply_scale([radius_x, radius_y, 1.0])
    rod.apply_translation([0.0, 0.0, 0.5 * (z0 + z1)])
    return rod


def _hull(points: Sequence[Sequence[float]]) -> trimesh.Trimesh:
    return trimesh.convex.convex_hull(np.asarray(points, dtype=np.float64))


def _rectangle(centre: np.ndarray, u: np.ndarray, v: np.ndarray, half_u: float, half_v: float):
    """Four corners of a rectangle spanned by unit vectors ``u`` and ``v``."""
    return [centre + su * half_u * u + sv * half_v * v for su in (-1, 1) for sv in (-1, 1)]


def _straight_handle_grasp(height: float) -> np.ndarray:
    """The grasp of a straight handle that runs up +z from the origin, at ``height``.

    Held from the +y side, the fingers closing along x (paintbrush, wooden spoon, ruler).
    """
    return grasp_pose([0.0, 0.0, height], approach=[0.0, -1.0, 0.0], closing=[1.0, 0.0, 0.0])


def _handle_end() -> np.ndarray:
    """The tooltip at the bare end of such a handle (the origin), facing -z: it taps.

    On the handle's axis the hand gives no tangent; +x is the width the fingers close across.
    """
    return frame_pose([0.0, 0.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0])


def _rotation_x(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def paintbrush(
    handle_length: float = 0.165,
    bristle_length: float = 0.06,
    bristle_width: float = 0.025,
    tip_half_thickness: float = 0.003,
    grasp_height: float = 0.09,
) -> ToolDesign:
    """A 25 cm flat paintbrush: oval handle, ferrule, tapered bristle block.

    Tool frame: origin at the handle butt, +z towards the bristles, the bristle block wide
    along x (2.5 cm) and thin along y (1 cm).  Held mid-handle from the +y side, square to
    the handle, fingers closing along x.  The arguments (m) shape a family member
    (:mod:`tooltransfer_env.tools.families`); the defaults are the built-in brush.
    """
    ferrule_start = handle_length - 0.005  # the ferrule sleeves the handle's last 5 mm
    base_z = ferrule_start + 0.03
    tip_z = base_z + bristle_length
    half_thick_base, half_thick_tip = 0.005, tip_half_thickness
    half_width = 0.5 * bristle_width
    bristles = _hull(
        [[sx * half_width, sy * half_thick_base, base_z] for sx in (-1, 1) for sy in (-1, 1)]
        + [
            [sx * (half_width - 0.001), sy * half_thick_tip, tip_z]
            for sx in (-1, 1)
            for sy in (-1, 1)
        ]
    )
    ferrule = _box([bristle_width + 0.003, 0.013, 0.03], [0.0, 0.0, ferrule_start + 0.015])
    parts = (
        Part(_rod(0.0095, 0.0075, 0.0, handle_length), WOOD, "wood"),
        Part(ferrule, SHEET_METAL_FERRULE, "ferrule"),
        Part(bristles, PACKED_BRISTLES, "bristles"),
    )
    # The working end: the two wide bristle faces, 1 cm above the tip; they lean by the taper.
    # The face on the hand's (+y) side pulls a box; the far face leads a sweep.
    tooltip_z = tip_z - 0.01
    taper = (half_thick_base - half_thick_tip) / (tip_z - base_z)
    face_y = half_thick_tip + taper * (tip_z - tooltip_z)
    tooltips = {
        "butt": _handle_end(),
        "bristles_near": frame_pose([0.0, face_y, tooltip_z], [0.0, 1.0, taper], [0, 0, 1]),
        "bristles_far": frame_pose([0.0, -face_y, tooltip_z], [0.0, -1.0, taper], [0, 0, 1]),
    }
    return ToolDesign(
        name="paintbrush",
        description="25 cm flat paintbrush (source tool): bristles hook and sweep, butt hammers",
        role="source",
        parts=parts,
        grasp=_straight_handle_grasp(grasp_height),
        tooltips=tooltips,
        task_tooltips={"hook": "bristles_near", "sweep": "bristles_far", "hammer": "butt"},
        coacd_threshold=0.02,
        coacd_max_pieces=8,
        rgba=(0.86, 0.56, 0.26, 1.0),
    )


def hammer(
    head_height: float = 0.284,
    face_reach: float = 0.062,
    claw_sweep_deg: float = 60.0,
    grasp_height: float = 0.075,
) -> ToolDesign:
    """A 30 cm claw hammer: oval hickory handle, steel head with a face and a curved claw.

    Tool frame: origin at the handle butt, +z up the handle, the head along x (face at +x,
    claw at −x).  Held 7.5 cm from the butt, the approach tilted 32° back along the handle
    and coming from the head's +y side, fingers closing across the handle's wide axis.  The
    arguments (m, deg) shape a family member; the defaults are the built-in hammer.
    """
    head_z = head_height
    head_radius = 0.013
    claw_radius, claw_sweep = 0.05, np.radians(claw_sweep_deg)
    claw_start = np.array([-0.013, 0.0, head_z])
    claw_centre = claw_start - [0.0, 0.0, claw_radius]
    stations = np.linspace(0.0, claw_sweep, 6)
    widths = np.linspace(0.022, 0.016, stations.size)
    thicknesses = np.linspace(0.012, 0.004, stations.size)
    rings = []
    for angle, width, thickness in zip(stations, widths, thicknesses, strict=True):
        centre = claw_centre + claw_radius * np.array([-np.sin(angle), 0.0, np.cos(angle)])
        radial = np.array([-np.sin(angle), 0.0, np.cos(angle)])
        rings.append(
            _rectangle(centre, radial, np.array([0.0, 1.0, 0.0]), thickness / 2, width / 2)
        )
    claw = [_hull(a + b) for a, b in itertools.pairwise(rings)]
    face_side = trimesh.creation.cylinder(
        radius=0.011,
        segment=[[0.0, 0.0, head_z], [face_reach - 0.007, 0.0, head_z]],
        sections=ROUND_SECTIONS,
    )
    face = trimesh.creation.cylinder(
        radius=head_radius,
        segment=[[face_reach - 0.01, 0.0, head_z], [face_reach, 0.0, head_z]],
        sections=ROUND_SECTIONS,
    )
    parts = (
        Part(_box([0.026, 2 * head_radius, 0.03], [0.0, 0.0, head_z]), STEEL, "steel"),
        Part(face_side, STEEL, "steel"),
        Part(face, STEEL, "steel"),
        *(Part(segment, STEEL, "steel") for segment in claw),
        Part(_rod(0.015, 0.011, 0.0, head_z + 0.01), WOOD, "wood"),
    )
    tip_angle = claw_sweep
    claw_tip = claw_centre + claw_radius * np.array([-np.sin(tip_angle), 0.0, np.cos(tip_angle)])
    claw_direction = np.array([-np.cos(tip_angle), 0.0, -np.sin(tip_angle)])
    grasp_point = np.array([0.0, 0.0, grasp_height])
    tooltips = {
        "face": frame_pose([face_reach, 0.0, head_z], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        "head_side": frame_pose([0.0, -head_radius, head_z], [0.0, -1.0, 0.0], [0, 0, 1]),
        "claw": frame_pose(claw_tip, claw_direction, claw_tip - grasp_point),
    }
    arm = np.array([-0.1, 0.8, -0.5])  # from the TCP back to the wrist, in tool coordinates
    closing = np.cross([0.0, 0.0, 1.0], arm)
    return ToolDesign(
        name="hammer",
        description="30 cm claw hammer (source tool): face hammers, head side sweeps, claw hooks",
        role="source",
        parts=parts,
        grasp=grasp_pose(grasp_point, approach=-arm, closing=closing),
        tooltips=tooltips,
        task_tooltips={"hook": "claw", "sweep": "head_side", "hammer": "face"},
        coacd_threshold=0.02,
        coacd_max_pieces=10,
        rgba=(0.5, 0.52, 0.56, 1.0),
    )


def spatula(
    crank_deg: float = 20.0,
    blade_length: float = 0.11,
    blade_width: float = 0.075,
    grasp_height: float = 0.05,
) -> ToolDesign:
    """A 28 cm nylon turner: flat handle, neck cranked 20°, 7.5 × 11 cm blade.

    Tool frame: origin at the handle butt, +z along the handle, blade width along x; the
    neck drops the blade towards −y.  Held 5 cm from the butt from the blade's top side,
    fingers closing across the handle's width.  The arguments (deg, m) shape a family
    member; the defaults are the built-in turner.
    """
    crank = np.radians(crank_deg)
    along = np.array([0.0, -np.sin(crank), np.cos(crank)])  # down the blade
    normal = np.array([0.0, -np.cos(crank), -np.sin(crank)])  # out of the top (handle) side
    rotation = _rotation_x(crank)  # takes +z to ``along`` and +y to ``-normal``
    neck_start = np.array([0.0, 0.0065, 0.145])  # at the handle's underside edge
    neck_length, blade_thickness = 0.04, 0.003
    blade_start = neck_start + neck_length * along
    front = blade_start + blade_length * along
    # The neck is twice the blade's thickness, flush with the blade's underside.
    neck_centre = neck_start + 0.5 * neck_length * along + 0.5 * blade_thickness * normal
    parts = (
        Part(_box([0.024, 0.013, 0.15], [0.0, 0.0, 0.075]), WOOD, "wood"),
        Part(_box([0.014, 0.006, neck_length], neck_centre, rotation), NYLON, "nylon"),
        Part(
            _box(
                [blade_width, blade_thickness, blade_length],
                blade_start + 0.5 * blade_length * along,
                rotation,
            ),
            NYLON,
            "nylon",
        ),
    )
    half = 0.5 * blade_thickness
    tooltips = {
        # The flat underside, mid-blade: it presses the way a turner flattens a burger.
        "blade_under": frame_pose(
            blade_start + 0.5 * blade_length * along - half * normal, -normal, along
        ),
        # Just behind the front edge, mid-width: the top face pulls like a hoe, the underside
        # leads a push like a scraper's.
        "blade_tip": frame_pose(front - 0.008 * along + half * normal, normal, along),
        "blade_edge": frame_pose(front - 0.008 * along - half * normal, -normal, along),
    }
    tilt = np.radians(15.0)
    arm = np.cos(tilt) * normal - np.sin(tilt) * along
    return ToolDesign(
        name="spatula",
        description="28 cm nylon turner (source tool): blade tip hooks, blade edge sweeps, "
        "blade underside hammers",
        role="source",
        parts=parts,
        grasp=grasp_pose([0.0, 0.0, grasp_height], approach=-arm, closing=[-1.0, 0.0, 0.0]),
        tooltips=tooltips,
        task_tooltips={"hook": "blade_tip", "sweep": "blade_edge", "hammer": "blade_under"},
        coacd_threshold=0.02,
        coacd_max_pieces=8,
        rgba=(0.78, 0.22, 0.16, 1.0),
    )


def mug(
    radius: float = 0.04,
    height: float = 0.10,
    loop_radius: float = 0.026,
    grasp_bend_deg: float = 45.0,
) -> ToolDesign:
    """A ceramic mug, 10 cm tall and 8 cm across, with a loop handle; held by the handle.

    Tool frame: origin at the centre of the bottom, +z up the mug's axis, handle on +x.  The
    fingers close across the loop (along y) at its upper outer bend, approaching along the
    loop's radius from above and outside.  The arguments (m, deg) shape a family member; the
    defaults are the built-in mug (5.5 mm wall, the loop's centre 3 mm outside the wall and
    at 55 % of the height).
    """
    inner_radius, bottom = radius - 0.0055, 0.006
    loop_centre = np.array([radius + 0.003, 0.0, 0.55 * height])
    tube_radius = 0.0065
    outer = trimesh.creation.cylinder(
        radius=radius, segment=[[0, 0, 0], [0, 0, height]], sections=MUG_SECTIONS
    )
    cavity = trimesh.creation.cylinder(
        radius=inner_radius, segment=[[0, 0, bottom], [0, 0, height + 0.01]], sections=MUG_SECTIONS
    )
    loop = trimesh.creation.torus(loop_radius, tube_radius, major_sections=24, minor_sections=12)
    loop.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1.0, 0.0, 0.0]))
    loop.apply_translation(loop_centre)
    parts = (
        Part(difference(outer, [cavity]), CERAMIC, "ceramic"),
        Part(difference(loop, [cavity]), CERAMIC, "ceramic"),
    )
    rim_x = -0.5 * (radius + inner_radius)
    tooltips = {
        "bottom": frame_pose([0.0, 0.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]),
        # The base 1.2 cm in from its edge opposite the handle: it leads a bottom-first sweep.
        "bottom_edge": frame_pose([-radius + 0.012, 0.0, 0.0], [0.0, 0.0, -1.0], [-1, 0, 0]),
        # The wall opposite the handle, 1.2 cm above the base: it can push too.
        "side_wall": frame_pose([-radius, 0.0, 0.012], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]),
        # The lip opposite the handle, the opening facing the work: it catches.
        "rim": frame_pose([rim_x, 0.0, height], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]),
    }
    bend = np.radians(grasp_bend_deg)
    outward = np.array([np.cos(bend), 0.0, np.sin(bend)])
    return ToolDesign(
        name="mug",
        description="10 cm ceramic mug held by its handle (replacement tool): rim hooks, "
        "bottom sweeps (edge first) and hammers",
        role="replacement",
        parts=parts,
        grasp=grasp_pose(loop_centre + loop_radius * outward, approach=-outward, closing=[0, 1, 0]),
        tooltips=tooltips,
        task_tooltips={"hook": "rim", "sweep": "bottom_edge", "hammer": "bottom"},
        coacd_threshold=0.04,
        coacd_max_pieces=20,
        rgba=(0.28, 0.46, 0.78, 1.0),
    )


def scrub_brush(
    length: float = 0.15,
    width: float = 0.06,
    back_height: float = 0.025,
    pad_depth: float = 0.02,
    grasp_inset: float = 0.025,
) -> ToolDesign:
    """A 15 × 6 cm wooden scrub-brush with a 2 cm bristle pad; held across one end.

    Tool frame: origin at the centre of the back's underside, the body long along x and
    6 cm wide along y, the back above (+z) and the bristles below.  The fingers close across
    the width near the +x end (``grasp_inset`` from it), approaching from above that end at
    40° to the body.  The arguments (m) shape a family member; the defaults are the built-in
    brush (its pad 5 mm in from the back's edges).
    """
    back = _box([length, width, back_height], [0.0, 0.0, 0.5 * back_height])
    pad = _box([length - 0.01, width - 0.01, pad_depth], [0.0, 0.0, -0.5 * pad_depth])
    free_end = -0.5 * length
    parts = (Part(back, LIGHT_WOOD, "wood"), Part(pad, BRISTLE_PAD, "bristles"))
    tooltips = {
        # The bristle pad near the free end: it sweeps.
        "bristles": frame_pose(
            [free_end + 0.015, 0.0, -pad_depth], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]
        ),
        # The flat wooden back near the free end: it pulls.
        "back": frame_pose([free_end + 0.01, 0.0, back_height], [0.0, 0.0, 1.0], [-1, 0, 0]),
        # The wooden end face of the free end: it strikes.  On the body's axis the hand gives
        # no tangent: +x points to the bristle side.
        "end": frame_pose([free_end, 0.0, 0.5 * back_height], [-1.0, 0.0, 0.0], [0, 0, -1]),
    }
    tilt = np.radians(40.0)
    arm = np.array([np.cos(tilt), 0.0, np.sin(tilt)])
    return ToolDesign(
        name="scrub-brush",
        description="15 x 6 cm scrub-brush (replacement tool): back hooks, bristles sweep, "
        "end hammers",
        role="replacement",
        parts=parts,
        grasp=grasp_pose(
            [-free_end - grasp_inset, 0.0, 0.5 * back_height], approach=-arm, closing=[0, -1, 0]
        ),
        tooltips=tooltips,
        task_tooltips={"hook": "back", "sweep": "bristles", "hammer": "end"},
        coacd_threshold=0.05,
        coacd_max_pieces=4,
        rgba=(0.62, 0.42, 0.22, 1.0),
    )


def wooden_spoon(
    handle_length: float = 0.24,
    handle_radius: float = 0.007,
    bowl_half_width: float = 0.0225,
    bowl_half_length: float = 0.0325,
    bowl_half_thickness: float = 0.007,
    grasp_height: float = 0.08,
) -> ToolDesign:
    """A wooden spoon: a round beech handle and a solid oval bowl at its end (not built in).

    Tool frame as the paintbrush's: origin at the butt, +z up the handle, the bowl wide along
    x and thin along y, held from the +y side with the fingers closing across the handle.
    Like the brush's bristles, the bowl works 1 cm short of its tip: its face on the hand's
    (+y) side hooks, its far face sweeps; the butt taps.  The defaults are the README's
    user-tool spoon (``examples/make_wooden_spoon.py``).
    """
    handle = _rod(handle_radius, handle_radius, 0.0, handle_length)
    bowl = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
    bowl.apply_scale([bowl_half_width, bowl_half_thickness, bowl_half_length])
    bowl_centre = np.array([0.0, 0.0, handle_length + bowl_half_length - 0.01])
    bowl.apply_translation(bowl_centre)
    parts = (Part(handle, WOOD, "wood"), Part(bowl, WOOD, "wood"))
    semi_axes = np.array([bowl_half_width, bowl_half_thickness, bowl_half_length])
    tooltips = {"butt": _handle_end()}
    for name, side in (("bowl_front", 1.0), ("bowl_back", -1.0)):
        # On the bowl's triangles (not the ideal ellipsoid), with the ellipsoid's normal there.
        inside = bowl_centre + np.array([0.0, 0.0, bowl_half_length - 0.01])
        hits = meshes.line_hits(bowl, inside, np.array([0.0, side, 0.0]))
        point = inside + np.array([0.0, side * hits[hits > 0].min(), 0.0])
        normal = (point - bowl_centre) / semi_axes**2
        tooltips[name] = frame_pose(point, normal, [0.0, 0.0, 1.0])
    return ToolDesign(
        name="wooden-spoon",
        description="wooden spoon (improvised tool): bowl front hooks, bowl back sweeps, butt taps",
        role="replacement",
        parts=parts,
        grasp=_straight_handle_grasp(grasp_height),
        tooltips=tooltips,
        task_tooltips={"hook": "bowl_front", "sweep": "bowl_back", "hammer": "butt"},
        coacd_threshold=0.03,
        coacd_max_pieces=8,
        rgba=(0.8, 0.62, 0.4, 1.0),
    )


def ruler(
    length: float = 0.30,
    width: float = 0.03,
    thickness: float = 0.004,
    grasp_height: float = 0.06,
) -> ToolDesign:
    """A flat wooden ruler held near one end (not built in).

    Tool frame: origin at the centre of the held end, +z along the ruler, its width along x
    and thickness along y; held from the +y side with the fingers closing across the width.
    Its far end works like a paintbrush's bristles: the near (+y) face hooks, the far face
    sweeps, and the held end's edge taps.
    """
    body = _box([width, thickness, length], [0.0, 0.0, 0.5 * length])
    face_z = length - 0.01
    half = 0.5 * thickness
    tooltips = {
        "near_face": frame_pose([0.0, half, face_z], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]),
        "far_face": frame_pose([0.0, -half, face_z], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]),
        "end": _handle_end(),
    }
    return ToolDesign(
        name="ruler",
        description="flat wooden ruler (improvised tool): far end's faces hook and sweep, "
        "held end taps",
        role="replacement",
        parts=(Part(body, WOOD, "wood"),),
        grasp=_straight_handle_grasp(grasp_height),
        tooltips=tooltips,
        task_tooltips={"hook": "near_face", "sweep": "far_face", "hammer": "end"},
        coacd_threshold=0.05,
        coacd_max_pieces=2,
        rgba=(0.9, 0.78, 0.45, 1.0),
    )


DESIGNS: dict[str, Callable[[], ToolDesign]] = {  # the built-in tools
    "paintbrush": paintbrush,
    "hammer": hammer,
    "spatula": spatula,
    "mug": mug,
    "scrub-brush": scrub_brush,
}
