"""A MuJoCo model drawn in a viser scene: one frame per body, one mesh per visible geom.

The meshes are built once from the model (boxes, capsules, cylinders, spheres, ellipsoids and
mesh geoms; planes are left out) and hung in their body's frame at the geom's local pose, so
redrawing a state only moves the body frames to ``xpos``/``xquat`` of an ``MjData``.  Only
bodies that moved are sent, so a new arm pose costs a dozen small messages.
"""

from __future__ import annotations

import mujoco
import numpy as np
import trimesh
import viser

DRAWN_GROUPS = (0, 1, 2)
"""Geom groups drawn: task objects (0) and visual geoms (1, 2); group 3 holds collision copies."""

_MOVED = 1e-9  # a body whose pose changed by less than this is not sent again


def geom_mesh(model: mujoco.MjModel, geom: int) -> trimesh.Trimesh | None:
    """The surface of geom ``geom`` in its own frame, or None for types not drawn (planes)."""
    kind, size = int(model.geom_type[geom]), model.geom_size[geom]
    types = mujoco.mjtGeom
    if kind == types.mjGEOM_BOX:
        return trimesh.creation.box(extents=2.0 * size)
    if kind == types.mjGEOM_CAPSULE:
        return trimesh.creation.capsule(height=2.0 * size[1], radius=size[0], count=(12, 12))
    if kind == types.mjGEOM_CYLINDER:
        return trimesh.creation.cylinder(radius=size[0], height=2.0 * size[1], sections=24)
    if kind == types.mjGEOM_SPHERE:
        return trimesh.creation.icosphere(subdivisions=2, radius=size[0])
    if kind == types.mjGEOM_ELLIPSOID:
        sphere = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
        sphere.apply_scale(size)
        return sphere
    if kind == types.mjGEOM_MESH:
        mesh = int(model.geom_dataid[geom])
        start, count = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
        face_start, face_count = model.mesh_faceadr[mesh], model.mesh_facenum[mesh]
        return trimesh.Trimesh(
            model.mesh_vert[start : start + count].copy(),
            model.mesh_face[face_start : face_start + face_count].copy(),
            process=False,
        )
    return None


def geom_rgba(model: mujoco.MjModel, geom: int) -> np.ndarray:
    """The colour MuJoCo draws a geom with: its material's, else its own ``rgba``."""
    material = int(model.geom_matid[geom])
    return model.mat_rgba[material] if material >= 0 else model.geom_rgba[geom]


class SceneView:
    """The drawn geoms of ``model`` under the viser node ``root``.

    Args:
        server: the viser server (or a client) to draw in.
        model: the compiled model.
        root: name of the scene node everything hangs under.
    """

    def __init__(self, server: viser.ViserServer, model: mujoco.MjModel, root: str) -> None:
        self.model = model
        self._frames: dict[int, viser.FrameHandle] = {}
        self._sent = np.full((model.nbody, 7), np.nan)
        for geom in range(model.ngeom):
            if int(model.geom_group[geom]) not in DRAWN_GROUPS:
                continue
            mesh = geom_mesh(model, geom)
            if mesh is None:
                continue
            body = int(model.geom_bodyid[geom])
            if body not in self._frames:
                self._frames[body] = server.scene.add_frame(f"{root}/body{body}", show_axes=False)
            rgba = geom_rgba(model, geom)
            server.scene.add_mesh_simple(
                f"{root}/body{body}/geom{geom}",
                mesh.vertices,
                mesh.faces,
                color=tuple(int(255 * c) for c in rgba[:3]),
                opacity=None if rgba[3] >= 1.0 else float(rgba[3]),
                position=model.geom_pos[geom],
                wxyz=model.geom_quat[geom],
            )

    def draw(self, data: mujoco.MjData) -> int:
        """Move every body frame whose pose in ``data`` changed; return how many moved."""
        poses = np.concatenate([data.xpos, data.xquat], axis=1)
        moved = 0
        for body, frame in self._frames.items():
            if np.all(np.abs(poses[body] - self._sent[body]) < _MOVED):
                continue
            frame.position = poses[body, :3]
            frame.wxyz = poses[body, 3:]
            self._sent[body] = poses[body]
            moved += 1
        return moved
