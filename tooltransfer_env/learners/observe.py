"""Fill a :class:`~tooltransfer_env.learners.TransferContext` from what the simulation observes.

A tool is observed through its surface mesh, placed in the gripper frame by its grasp, a
seeded point cloud sampled on it, and its mass (:func:`observe_tool`).  A task's contacts
come from replaying the source tool's demonstration plan in the task's scene and reading
MuJoCo's contacts between the tool's geoms and the task's movable objects
(:func:`demonstration_contacts`); the replacement's contacts on a corrected task come from
replaying the correction episode, the source's plan moved to each confirmed pose, with the
replacement (:func:`correction_contacts`).  Only meshes, grasps and masses are read from a
tool: its tooltip frames never reach the context, so a tool stripped of them gives the same
context.

Everything is cached per process: the observations per tool, the contacts per (plan, task,
tool, seed) and per correction matrix.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

from tooltransfer_env import geometry as geo
from tooltransfer_env import tools
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.corrections.oracle import CORRECTION_TIME, HOLD_TIME, CorrectionOracle
from tooltransfer_env.corrections.teachers import Correction, Keyframe, TeachingSession
from tooltransfer_env.envs.tool_transfer import ToolTransferEnv
from tooltransfer_env.learners import (
    Contacts,
    CorrectedTask,
    TaskDemonstration,
    ToolObservation,
    TransferContext,
)
from tooltransfer_env.skills.demos import plan_targets
from tooltransfer_env.skills.plan import Plan
from tooltransfer_env.tools.tool import Tool

CLOUD_POINTS = 2000
"""Points sampled on each tool's surface: about 5 mm apart on a 25 cm tool."""
CLOUD_SEED = 0
"""Seed of the point-cloud sample (a tool's cloud is the same in every cell)."""


def sample_surface(
    vertices: np.ndarray, faces: np.ndarray, count: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """``count`` points uniform by area on a triangle mesh, and the faces' unit normals there."""
    corners = vertices[faces]
    cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    area = np.linalg.norm(cross, axis=1)
    chosen = rng.choice(len(faces), size=count, p=area / area.sum())
    u, v = rng.random(count), rng.random(count)
    flip = u + v > 1.0
    u[flip], v[flip] = 1.0 - u[flip], 1.0 - v[flip]
    triangle = corners[chosen]
    points = triangle[:, 0] + u[:, None] * (triangle[:, 1] - triangle[:, 0])
    points += v[:, None] * (triangle[:, 2] - triangle[:, 0])
    normals = cross[chosen] / area[chosen, None]
    return points, normals


@functools.lru_cache(maxsize=16)
def observe_tool(tool: Tool) -> ToolObservation:
    """A tool's mesh, point cloud with normals (gripper frame) and mass; no tooltip frame."""
    # Imported here, not with the module: trimesh takes ~1.5 s to import, and a grid worker
    # whose learners take no context never observes a tool.
    from tooltransfer_env.tools.meshes import read_obj

    mesh = read_obj(tool.visual_mesh)
    vertices = geo.transform_points(tool.grasp, np.asarray(mesh.vertices, dtype=np.float64))
    faces = np.asarray(mesh.faces, dtype=np.int64)
    points, normals = sample_surface(
        vertices, faces, CLOUD_POINTS, np.random.default_rng(CLOUD_SEED)
    )
    return ToolObservation(vertices, faces, points, normals, tool.mass)


def _object_bodies(model: mujoco.MjModel, task: str) -> np.ndarray:
    """Ids of the task's objects a tool acts on: its bodies (``<task>/...``) that can move.

    A fixture (the hammer's peg holder) is left out: a tool resting on it does no work.
    """
    return np.array(
        [
            i
            for i in range(model.nbody)
            if model.body(i).name.startswith(f"{task}/") and model.body_jntnum[i] > 0
        ],
        dtype=int,
    )


def _touches(env: ToolTransferEnv, tool_body: int, objects: np.ndarray) -> list[np.ndarray]:
    """This step's contacts of the tool with the objects: rows ``[point(3), normal(3)]``, world."""
    model, data = env.model, env.data
    rows = []
    for contact in data.contact[: data.ncon]:
        body1, body2 = model.geom_bodyid[contact.geom1], model.geom_bodyid[contact.geom2]
        if body1 == tool_body and body2 in objects:
            sign = 1.0  # MuJoCo's normal points from geom1 to geom2: tool → object
        elif body2 == tool_body and body1 in objects:
            sign = -1.0
        else:
            continue
        rows.append(np.concatenate([contact.pos, sign * contact.frame[:3]]))
    return rows


class _ContactLog:
    """Where a tool touched a task's objects, step by step, in the tool's gripper frame."""

    def __init__(self, env: ToolTransferEnv, tool: Tool, task: str) -> None:
        self._env = env
        self._tool_body = env.model.body(tools.tool_body_name(tool)).id
        self._objects = _object_bodies(env.model, task)
        self._points: list[np.ndarray] = []
        self._normals: list[np.ndarray] = []
        self._times: list[np.ndarray] = []

    def record(self, time: float) -> None:
        """Read this step's contacts (``time``: s since the replay started)."""
        rows = _touches(self._env, self._tool_body, self._objects)
        if not rows:
            return
        world = np.array(rows)
        tcp = self._env.tcp_pose()
        self._points.append(geo.transform_points(geo.inverse(tcp), world[:, :3]))
        self._normals.append(geo.rotate(geo.conjugate(tcp[3:]), world[:, 3:]))
        self._times.append(np.full(len(rows), time))

    def contacts(self) -> Contacts:
        """Everything recorded."""
        if not self._points:
            return Contacts(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0))
        return Contacts(
            np.concatenate(self._points), np.concatenate(self._normals), np.concatenate(self._times)
        )


def demonstration_contacts(
    plan: Plan, task: str, tool: Tool, seed: int | None, randomize: bool
) -> Contacts:
    """Replay ``plan`` with ``tool`` in ``task``'s episode ``seed``; where the tool touched.

    Points and normals are in the tool's gripper (TCP) frame at the moment of contact.
    ``tool`` must be registered (the scene is built from its name).
    """
    env = ToolTransferEnv(task=task, tool=tool.name, control_mode="ee_pose", randomize=randomize)
    try:
        env.reset(seed=seed)
        log = _ContactLog(env, tool, task)
        for step, target in enumerate(plan_targets(plan, env.dt, env.tcp_pose())):
            env.step(target)
            log.record((step + 1) * env.dt)
    finally:
        env.close()
    return log.contacts()


class _CorrectionWindows(gym.Wrapper):
    """Steps the env; logs the tool's contacts while a confirmed correction is executed.

    A window opens when the replayed teacher answers a keyframe with a correction and lasts
    while the oracle moves the arm to the confirmed pose (:data:`CORRECTION_TIME`) and holds
    it there (:data:`HOLD_TIME`); between windows the arm follows the source's plan, which is
    not the teacher's doing.
    """

    def __init__(self, env: ToolTransferEnv, log: _ContactLog) -> None:
        super().__init__(env)
        self._log = log
        self._steps = 0
        self._window = range(0)

    def open_window(self) -> None:
        """Log the steps of the correction that starts now."""
        steps = round((CORRECTION_TIME + HOLD_TIME) / self.env.unwrapped.dt)
        self._window = range(self._steps, self._steps + steps)

    def reset(self, **kwargs: Any) -> Any:
        """Reset, and start the log's clock (a replay that undoes starts over)."""
        self._steps, self._window = 0, range(0)
        return self.env.reset(**kwargs)

    def step(self, action: Any) -> Any:
        """One step, then its contacts if a correction is being executed."""
        result = self.env.step(action)
        if self._steps in self._window:
            self._log.record((self._steps + 1) * self.env.unwrapped.dt)
        self._steps += 1
        return result


class _Replay:
    """A teacher that gives a recorded matrix's answers: its confirmed poses, in order."""

    def __init__(self, corrections: CorrectionMatrix, windows: _CorrectionWindows) -> None:
        self._corrections = corrections
        self._windows = windows
        self._mask = corrections.corrected_rows()

    def begin(self, session: TeachingSession) -> None:
        """Nothing to prepare: the answers are recorded."""

    def correct(self, keyframe: Keyframe) -> Correction:
        """The recorded answer at this keyframe (a correction opens a contact window)."""
        corrected = bool(self._mask[keyframe.index])
        if corrected:
            self._windows.open_window()
        return Correction(self._corrections.corrected[keyframe.index], corrected)


def correction_contacts(
    corrections: CorrectionMatrix,
    plan: Plan,
    task: str,
    source: Tool,
    replacement: Tool,
    seed: int | None,
    randomize: bool,
) -> Contacts:
    """Where ``replacement`` touched ``task``'s objects while ``corrections`` were executed.

    The correction episode is replayed as the oracle ran it: ``plan`` (the source's plan of
    ``task`` in episode ``seed``) executed with the replacement, moved to each confirmed pose
    of ``corrections`` at its keyframe, held, and blended back onto the plan.  The contacts
    are those of the moves to the confirmed poses and the holds there, when the teacher had
    the arm; points and normals are in the replacement's gripper (TCP) frame.
    """
    if len(corrections) != len(plan.keyframe_times):
        raise ValueError(
            f"the correction matrix has {len(corrections)} rows and the plan "
            f"{len(plan.keyframe_times)} keyframes; a correction episode has one row per keyframe"
        )
    env = ToolTransferEnv(
        task=task, tool=replacement.name, control_mode="ee_pose", randomize=randomize
    )
    try:
        log = _ContactLog(env, replacement, task)
        windows = _CorrectionWindows(env, log)
        oracle = CorrectionOracle(windows, source.name, _Replay(corrections, windows))
        oracle.collect(plan, seed=seed)
    finally:
        env.close()
    return log.contacts()


_contacts_cache: dict[tuple, Contacts] = {}
_CONTACTS_CACHE_SIZE = 64


def _cached(key: tuple, make: Any) -> Contacts:
    """``make()``, remembered by ``key`` (the oldest of :data:`_CONTACTS_CACHE_SIZE` goes)."""
    if key not in _contacts_cache:
        if len(_contacts_cache) >= _CONTACTS_CACHE_SIZE:
            _contacts_cache.pop(next(iter(_contacts_cache)))
        _contacts_cache[key] = make()
    return _contacts_cache[key]


def _plan_key(plan: Plan) -> tuple[bytes, bytes]:
    return plan.poses.tobytes(), plan.times.tobytes()


def _demonstration(plan: Plan) -> TaskDemonstration:
    return TaskDemonstration(plan.times, plan.poses, plan.keyframe_times, plan.constraints)


def _source_contacts(
    plan: Plan, task: str, tool: Tool, seed: int | None, randomize: bool
) -> Contacts:
    key = ("demonstration", *_plan_key(plan), task, id(tool), seed, randomize)
    return _cached(key, lambda: demonstration_contacts(plan, task, tool, seed, randomize))


def corrected_task(
    corrections: CorrectionMatrix,
    plan: Plan,
    source: Tool,
    replacement: Tool,
    seed: int | None,
    randomize: bool,
) -> CorrectedTask:
    """What the robot observed on the task ``corrections`` were given on (``corrections.task``).

    ``plan`` is the source's plan of that task in episode ``seed``, the one the teacher
    corrected.
    """
    task = corrections.task
    if task is None:
        raise ValueError("the correction matrix does not say which task it was given on")
    matrix_key = (corrections.original.tobytes(), corrections.corrected.tobytes())
    key = ("corrections", *matrix_key, *_plan_key(plan), task, id(source), id(replacement))
    replacement_contacts = _cached(
        (*key, seed, randomize),
        lambda: correction_contacts(corrections, plan, task, source, replacement, seed, randomize),
    )
    return CorrectedTask(
        demonstration=_demonstration(plan),
        source_contacts=_source_contacts(plan, task, source, seed, randomize),
        replacement_contacts=replacement_contacts,
    )


def transfer_context(
    source: Tool,
    replacement: Tool,
    target_task: str,
    plan: Plan,
    corrected: Sequence[tuple[CorrectionMatrix, Plan]],
    seed: int | None,
    randomize: bool,
) -> TransferContext:
    """The context for transferring ``target_task`` from ``source`` to ``replacement``.

    ``plan`` is the source tool's plan of ``target_task`` in episode ``seed``; ``corrected``
    pairs each correction matrix (the full one, which names its task) with the source's plan
    the teacher corrected.
    """
    tasks_corrected = tuple(
        corrected_task(matrix, corrected_plan, source, replacement, seed, randomize)
        for matrix, corrected_plan in corrected
    )
    return TransferContext(
        source=observe_tool(source),
        replacement=observe_tool(replacement),
        same_task=[matrix.task for matrix, _ in corrected] == [target_task],
        demonstration=_demonstration(plan),
        contacts=_source_contacts(plan, target_task, source, seed, randomize),
        corrected_tasks=tasks_corrected,
    )
