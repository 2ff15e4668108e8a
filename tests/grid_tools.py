"""A user tool that tests register in the benchmark grid with ``--import grid_tools``.

Importing the module writes a 23 cm paddle mesh (a round handle and a flat blade) into the
temporary directory and registers it as ``grid-paddle`` with ``tools.from_mesh``.
"""

import tempfile
from pathlib import Path

import trimesh

from tooltransfer_env import tools
from tooltransfer_env.tools.frames import frame_pose, grasp_pose

NAME = "grid-paddle"


def _paddle_mesh() -> Path:
    handle = trimesh.creation.cylinder(radius=0.01, segment=[[0, 0, 0], [0, 0, 0.16]], sections=32)
    blade = trimesh.creation.box(
        [0.06, 0.01, 0.08], transform=trimesh.transformations.translation_matrix([0, 0, 0.19])
    )
    path = Path(tempfile.gettempdir()) / "tooltransfer_grid_paddle.stl"
    trimesh.boolean.union([handle, blade], engine="manifold").export(path)
    return path


PADDLE = tools.from_mesh(
    _paddle_mesh(),
    name=NAME,
    grasp=grasp_pose([0.0, 0.0, 0.07], approach=[0, -1, 0], closing=[1, 0, 0]),
    tooltips={
        "face": frame_pose([0.0, 0.005, 0.22], [0, 1, 0], [0, 0, 1]),
        "back": frame_pose([0.0, -0.005, 0.22], [0, -1, 0], [0, 0, 1]),
        "butt": frame_pose([0.0, 0.0, 0.0], [0, 0, -1], [1, 0, 0]),
    },
    task_tooltips={"hook": "face", "sweep": "back", "hammer": "butt"},
    mass=0.12,
    description="a test paddle",
)
