"""Write ``examples/wooden_spoon.stl``: a 30 cm wooden spoon, the user-tool example of the README.

A round beech handle (Ø 14 mm, 24 cm) along +z from the butt at the origin, ending in a solid
oval bowl 6.5 cm long, 4.5 cm wide and 1.4 cm thick - the shape of a kitchen spoon a person
might improvise with for hooking, sweeping or tapping.  ``python examples/make_wooden_spoon.py``
rebuilds the file, which is committed.
"""

from pathlib import Path

import numpy as np
import trimesh

HANDLE_RADIUS = 0.007
HANDLE_LENGTH = 0.24
BOWL_SEMI_AXES = (0.0225, 0.007, 0.0325)
"""Half width (x), half thickness (y) and half length (z) of the oval bowl (m)."""
BOWL_CENTRE = (0.0, 0.0, HANDLE_LENGTH + BOWL_SEMI_AXES[2] - 0.01)
"""The handle runs 1 cm into the bowl."""


def wooden_spoon() -> trimesh.Trimesh:
    """The spoon as one watertight mesh (trimesh primitives and a manifold union)."""
    handle = trimesh.creation.cylinder(
        radius=HANDLE_RADIUS, segment=[[0, 0, 0], [0, 0, HANDLE_LENGTH]], sections=24
    )
    bowl = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
    bowl.apply_scale(BOWL_SEMI_AXES)
    bowl.apply_translation(BOWL_CENTRE)
    return trimesh.boolean.union([handle, bowl], engine="manifold")


if __name__ == "__main__":
    path = Path(__file__).with_name("wooden_spoon.stl")
    mesh = wooden_spoon()
    mesh.export(path)
    print(
        f"wrote {path}: {len(mesh.faces)} faces, watertight {mesh.is_watertight}, "
        f"{mesh.volume * 1e6:.1f} cm³, extents {np.round(mesh.extents, 3)} m"
    )
