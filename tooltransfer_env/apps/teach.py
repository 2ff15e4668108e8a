"""A person corrects the keyframes in a web browser: the browser teacher and ``tooltransfer-teach``.

:class:`BrowserTeacher` follows the teacher protocol
(:mod:`tooltransfer_env.corrections.teachers`), so the
correction oracle drives it like any simulated teacher (``teacher="browser"``).  It serves a
local viser page showing the scene at the paused keyframe: the arm and the replacement tool,
the source tool as a translucent ghost where the plan puts it (its task tooltip marked), and
the keyframe's index, time and constraint label.  The person moves the gripper with a
transform gizmo, with nudge buttons in fixed steps, or by typing a pose; the arm follows
through inverse kinematics solved on a copy of the simulation state (the oracle's env is never
stepped by the teacher).  *Confirm* returns the shown pose, *Confirm unchanged* the attempted
one, *Undo* takes back the previous confirmation.  A pose the arm cannot reach is shown as
such and cannot be confirmed.

Robustness: the server listens on 127.0.0.1 unless told otherwise (with a warning); every value
from the page is checked (finite, in range, the right shape) and rejected with a message on
the page, never by an exception in the server; the answers so far are saved atomically as a
partial :class:`~tooltransfer_env.corrections.CorrectionMatrix` after every confirmation or
undo, and a session started again for the same task, tools and seed resumes from it.
"""

from __future__ import annotations

import argparse
import ipaddress
import math
import queue
import re
import socket
import sys
import threading
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np
import trimesh
import viser

from tooltransfer_env import geometry as geo
from tooltransfer_env import tasks, tools
from tooltransfer_env.apps.scene_view import SceneView
from tooltransfer_env.corrections import CorrectionMatrix, matrix_file_name
from tooltransfer_env.corrections.oracle import CorrectionOracle
from tooltransfer_env.corrections.teachers import UNDO, Correction, Keyframe, TeachingSession
from tooltransfer_env.envs.tool_transfer import WORKSPACE_HIGH, WORKSPACE_LOW, ToolTransferEnv
from tooltransfer_env.geometry import Array
from tooltransfer_env.robot.ik import InverseKinematics
from tooltransfer_env.skills.demos import demonstrate, task_model
from tooltransfer_env.validation import check_choice, check_output_file, check_seed

if TYPE_CHECKING:
    from tooltransfer_env.corrections.teachers import _Undo

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8080
DEFAULT_TASK, DEFAULT_SOURCE, DEFAULT_REPLACEMENT = "hammer", "hammer", "mug"
"""The session ``tooltransfer-teach`` starts without arguments (hammering: 7 keyframes)."""

NUDGE_STEP_M = 0.005
"""Translation (m) of one nudge."""
NUDGE_STEP_DEG = 5.0
"""Rotation (degrees) of one turn nudge, about a world axis through the replacement tooltip."""
MOVES = {"-X": (0, -1), "+X": (0, 1), "-Y": (1, -1), "+Y": (1, 1), "-Z": (2, -1), "+Z": (2, 1)}
TURNS = {
    "-Rx": (0, -1),
    "+Rx": (0, 1),
    "-Ry": (1, -1),
    "+Ry": (1, 1),
    "-Rz": (2, -1),
    "+Rz": (2, 1),
}
MAX_TEXT = 200
"""Longest typed pose accepted (characters)."""
UNIT_TOLERANCE = 0.01
"""A quaternion from the page may differ from unit norm by this much (it is normalized)."""
FINISH_GRACE = 1.0
"""Seconds the page stays served after the matrix is saved (so it can say so)."""
_WAIT = 0.2  # s between checks for an answer, so that Ctrl-C stops a waiting session


class PageInputError(ValueError):
    """A value from the page that cannot be used (malformed or out of range)."""


def check_page_pose(position: Any, quaternion: Any) -> Array:
    """The pose ``[position, quaternion]`` sent by the page, validated and normalized.

    Raises:
        PageInputError: not three and four finite numbers, a quaternion far from unit norm,
            or a position outside the box the env keeps TCP targets in.
    """
    try:
        p = np.array(position, dtype=np.float64)
        q = np.array(quaternion, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise PageInputError(f"a pose needs numbers; got {position!r}, {quaternion!r}") from error
    if p.shape != (3,) or q.shape != (4,):
        raise PageInputError(
            f"a pose is 3 position and 4 quaternion numbers; got shapes {p.shape}, {q.shape}"
        )
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(q))):
        raise PageInputError("a pose must be finite (no NaN or infinity)")
    norm = float(np.linalg.norm(q))
    if abs(norm - 1.0) > UNIT_TOLERANCE:
        raise PageInputError(f"the quaternion must have unit norm; got norm {norm:.4g}")
    low, high = np.array(WORKSPACE_LOW), np.array(WORKSPACE_HIGH)
    if np.any(p < low) or np.any(p > high):
        raise PageInputError(
            f"position {np.round(p, 3).tolist()} m is outside the workspace box "
            f"{list(WORKSPACE_LOW)} .. {list(WORKSPACE_HIGH)} m"
        )
    return geo.make_pose(p, q / norm)


def parse_pose_text(text: Any) -> Array:
    """A pose typed on the page: ``x y z qw qx qy qz`` (m; commas or spaces), validated."""
    if not isinstance(text, str) or len(text) > MAX_TEXT:
        raise PageInputError(f"type a pose as up to {MAX_TEXT} characters of text")
    parts = [part for part in re.split(r"[\s,;\[\]()]+", text) if part]
    if len(parts) != geo.POSE_SIZE:
        raise PageInputError(f"type 7 numbers: x y z (m) qw qx qy qz; got {len(parts)} items")
    try:
        numbers = [float(part) for part in parts]
    except ValueError as error:
        raise PageInputError(f"type 7 numbers: x y z (m) qw qx qy qz; {error}") from error
    return check_page_pose(numbers[:3], numbers[3:])


def nudged(pose: Array, button: str, pivot: Array) -> Array:
    """``pose`` after one nudge ``button`` (a key of :data:`MOVES` or :data:`TURNS`)."""
    if button in MOVES:
        axis, sign = MOVES[button]
        moved = pose.copy()
        moved[axis] += sign * NUDGE_STEP_M
        return moved
    if button in TURNS:
        axis, sign = TURNS[button]
        turn = geo.quat_from_axis_angle(np.eye(3)[axis], sign * math.radians(NUDGE_STEP_DEG))
        position = pivot + geo.rotate(turn, pose[:3] - pivot)
        return geo.make_pose(position, geo.multiply(turn, pose[3:]))
    raise PageInputError(f"unknown nudge {button!r}; valid: {', '.join([*MOVES, *TURNS])}")


def exposure_warning(host: str) -> str | None:
    """The warning due when the page listens on ``host`` (None for a loopback address)."""
    try:
        loopback = host == "localhost" or ipaddress.ip_address(host).is_loopback
    except ValueError:  # a host name: it may resolve to any interface
        loopback = False
    if loopback:
        return None
    return (
        f"the teaching page listens on {host}, not on loopback: anyone who can reach this "
        "address can move the arm and confirm corrections"
    )


def partial_path(out: str | Path) -> Path:
    """Where the answers so far are kept while the matrix ``out`` is being made."""
    out = Path(out)
    return out.with_name(f"{out.name.removesuffix('.npz')}.partial.npz")


@dataclass(frozen=True)
class _Answer:
    keyframe: Keyframe
    correction: Correction


class BrowserTeacher:
    """A person answering the oracle's keyframes in a web browser (see the module docstring).

    Args:
        host: address to listen on; anything but loopback is warned about (anyone who reaches
            it can control the session).
        port: TCP port (0: any free port); a port that is taken is refused (``ValueError``).
        partial: file the answers so far are saved to after every confirmation, and resumed
            from when it matches the session (default: ``<task>_<source>_<replacement>
            _seed<seed>.partial.npz`` in the working directory).
    """

    def __init__(
        self, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, partial: str | Path | None = None
    ) -> None:
        self.host, self.port = host, int(port)
        self.partial = None if partial is None else Path(partial)
        self.server: viser.ViserServer | None = None
        self._lock = threading.RLock()
        self._answers_queue: queue.Queue[tuple[int, Correction | _Undo]] = queue.Queue()
        self._answers: list[_Answer] = []
        self._resumed: list[Correction] = []
        self._active: Keyframe | None = None
        self._target: Array | None = None
        self._reachable = False
        self._serial = 0
        self.rejections = 0
        """Page inputs rejected so far (malformed or out of range)."""
        self.updates = 0
        """Target poses shown so far (the ``pose #`` counter on the page)."""

    # ------------------------------------------------------------------ protocol

    def describe(self) -> dict[str, Any]:
        """Who answered: a person, through this page, with these nudge steps."""
        return {
            "kind": "person",
            "interface": "browser",
            "nudge_step_m": NUDGE_STEP_M,
            "nudge_step_deg": NUDGE_STEP_DEG,
        }

    @property
    def url(self) -> str:
        """The page's address (once the session has begun)."""
        if self.server is None:
            raise RuntimeError("the browser teacher's server starts in begin(session)")
        host = self.server.get_host()
        return f"http://{'127.0.0.1' if host == 'localhost' else host}:{self.server.get_port()}"

    @property
    def keyframe(self) -> Keyframe | None:
        """The keyframe the page waits for an answer to; None while the arm moves."""
        return self._active

    @property
    def target(self) -> Array | None:
        """The pose Confirm would answer (a copy); None before the first keyframe."""
        return None if self._target is None else self._target.copy()

    @property
    def target_reachable(self) -> bool:
        """Whether the arm reaches :attr:`target` (Confirm refuses a pose it does not)."""
        return self._reachable

    @property
    def status(self) -> str:
        """The page's status line (what was confirmed, rejected or is awaited)."""
        return self._message.content if self.server is not None else ""

    @property
    def controls(self) -> dict[str, Any]:
        """The page's controls by name (viser handles), e.g. for a script driving the page.

        ``moves`` and ``turns`` (button groups, nudges named as in :data:`MOVES` and
        :data:`TURNS`), ``typed`` (the typed pose), ``reset``, ``confirm``, ``unchanged``,
        ``undo``; empty before the session has begun.
        """
        if self.server is None:
            return {}
        names = ("moves", "turns", "typed", "reset", "confirm", "unchanged", "undo")
        return {name: getattr(self, f"_{name}") for name in names}

    def begin(self, session: TeachingSession) -> None:
        """Start the page (once) and draw the session's scene; resume saved answers."""
        env = session.env
        self.session = session
        self._task = session.task
        self._keyframes = len(session.plan.keyframe_times)
        self._source = tools.get(session.source_tool)
        self._replacement_tip = env.scene.tool.tooltip_in_tcp(self._task)
        self._ik = InverseKinematics(env.model)
        self._data = mujoco.MjData(env.model)
        self._arm_qpos = env.scene.arm.qpos
        if self.partial is None:
            self.partial = partial_path(
                matrix_file_name(
                    self._task, session.source_tool, session.replacement_tool, session.seed
                )
            )
        self._answers, self._resumed = [], self._load_partial(session)
        if self.server is None:
            self._start_server()
        self._draw_session(session)

    def correct(self, keyframe: Keyframe) -> Correction | _Undo:
        """Show ``keyframe`` on the page and wait for the person's answer."""
        index = keyframe.index
        if index < len(self._resumed):
            answer = self._resumed[index]
            self._answers.append(_Answer(keyframe, answer))
            return answer
        self._show(keyframe)
        while True:
            try:
                serial, answer = self._answers_queue.get(timeout=_WAIT)
            except queue.Empty:
                if self.server is None:
                    raise RuntimeError(
                        f"the teaching page was closed before keyframe {index} was answered"
                    ) from None
                continue
            if serial == self._serial:
                break
        if answer is UNDO:
            self._answers.pop()
            self._resumed = self._resumed[: len(self._answers)]
        else:
            self._answers.append(_Answer(keyframe, answer))
        self._save_partial()
        return answer

    def finish(self, text: str) -> None:
        """Tell the page the session is over (``text``: where the matrix went)."""
        with self._lock:
            self._active = None
            self._header.content = f"**Done.** {text}"
            self._message.content = "All keyframes confirmed; you can close this tab."
            self._enable(False)

    def close(self) -> None:
        """Stop the page's server."""
        if self.server is not None:
            self.server.stop()
            self.server = None

    # ------------------------------------------------------------------ page

    def _start_server(self) -> None:
        warning = exposure_warning(self.host)
        if warning is not None:
            warnings.warn(warning, stacklevel=3)
        server = viser.ViserServer(host=self.host, port=self.port, verbose=False)
        if self.port and server.get_port() != self.port:  # viser moved on to a free port
            server.stop()
            raise ValueError(
                f"port {self.port} on {self.host} is taken (another tooltransfer-teach?); stop "
                "that program or choose another port (0: any free port)"
            )
        self.server = server
        server.scene.set_up_direction("+z")
        server.scene.configure_fog(0.0, 0.0, enabled=False)
        server.scene.configure_default_lights(cast_shadow=False)  # software WebGL stays fluid
        server.gui.configure_theme(control_width="large")
        gui = server.gui
        self._header = gui.add_markdown("Starting…")
        self._message = gui.add_markdown("")
        self._pose_text = gui.add_markdown("")
        self._moves = gui.add_button_group(f"Move {NUDGE_STEP_M * 1000:g} mm", tuple(MOVES))
        self._turns = gui.add_button_group(f"Turn {NUDGE_STEP_DEG:g}°", tuple(TURNS))
        self._typed = gui.add_text("Type pose", "", hint="x y z (m) qw qx qy qz, then Enter")
        self._reset = gui.add_button("Back to attempted pose")
        self._confirm = gui.add_button("Confirm", color="green")
        self._unchanged = gui.add_button("Confirm unchanged")
        self._undo = gui.add_button("Undo last confirmation", color="red")
        self._add_gizmo(geo.IDENTITY_POSE)
        self._moves.on_click(lambda event: self._on_nudge(event.target.value))
        self._turns.on_click(lambda event: self._on_nudge(event.target.value))
        self._typed.on_update(lambda event: self._on_typed(event.target.value))
        self._reset.on_click(lambda _: self._on_reset())
        self._confirm.on_click(lambda _: self._on_confirm())
        self._unchanged.on_click(lambda _: self._on_unchanged())
        self._undo.on_click(lambda _: self._on_undo())
        server.on_client_connect(lambda _: self._on_connect())
        self._enable(False)
        print(f"Correct the keyframes at {self.url}", flush=True)

    def _draw_session(self, session: TeachingSession) -> None:
        server = self.server
        assert server is not None
        with self._lock:
            env = session.env
            self._view = SceneView(server, env.model, "/world")
            ghost = trimesh.load(self._source.visual_mesh, force="mesh")
            self._ghost = server.scene.add_mesh_simple(
                "/ghost", ghost.vertices, ghost.faces, color=(250, 170, 40), opacity=0.35
            )
            self._ghost_tip = server.scene.add_icosphere(
                "/ghost_tip", radius=0.008, color=(250, 120, 0), opacity=0.6
            )
            self._tip = server.scene.add_icosphere("/tip", radius=0.006, color=(30, 120, 255))
            low, high = np.array(WORKSPACE_LOW), np.array(WORKSPACE_HIGH)
            server.initial_camera.look_at = (low + high) / 2 * (1, 1, 0) + (0, 0, 0.15)
            server.initial_camera.position = (1.25, -0.75, 0.75)
            self._header.content = (
                f"**{session.task}** with **{session.replacement_tool}** instead of "
                f"**{session.source_tool}** (seed {session.seed}): waiting for the arm…"
            )

    def _add_gizmo(self, pose: Array) -> None:
        """The gripper's transform gizmo at ``pose`` (made anew after a malformed drag)."""
        assert self.server is not None
        self._gizmo = self.server.scene.add_transform_controls(
            "/gizmo",
            scale=0.12,
            depth_test=False,
            line_width=3.0,
            position=pose[:3],
            wxyz=pose[3:],
        )
        self._gizmo.on_update(self._on_gizmo)

    def _enable(self, enabled: bool) -> None:
        # (viser's button groups cannot be disabled; their events are checked like all others)
        for handle in (
            self._typed,
            self._reset,
            self._confirm,
            self._unchanged,
            self._undo,
        ):
            handle.disabled = not enabled
        self._gizmo.visible = enabled

    def _show(self, keyframe: Keyframe) -> None:
        """Draw the paused arm and the ghost at ``keyframe``; make the page answerable."""
        env = self.session.env
        with self._lock, self._server_atomic():
            self._data.qpos[:] = env.data.qpos
            self._data.mocap_pos[:] = env.data.mocap_pos
            self._data.mocap_quat[:] = env.data.mocap_quat
            mujoco.mj_kinematics(env.model, self._data)
            self._view.draw(self._data)
            attempted = keyframe.attempted
            ghost = geo.compose(attempted, self._source.grasp)
            self._ghost.position, self._ghost.wxyz = ghost[:3], ghost[3:]
            self._ghost_tip.position = geo.compose(
                attempted, self._source.tooltip_in_tcp(self._task)
            )[:3]
            self._serial += 1
            self._active = keyframe
            self._q = self._data.qpos[self._arm_qpos].copy()
            self._shown_at = time.monotonic() if self.server.get_clients() else None
            self._inputs = 0
            self._header.content = (
                f"**Keyframe {keyframe.index + 1} / {self._keyframes}** · t = {keyframe.time:.2f} s"
                f" · constraint `{keyframe.constraint}`"
            )
            self._message.content = (
                "Move the gripper (gizmo, buttons or a typed pose), then Confirm."
            )
            self._enable(True)
            self._set_target(attempted, move_gizmo=True)

    def _server_atomic(self):
        assert self.server is not None
        return self.server.atomic()

    def _set_target(self, pose: Array, move_gizmo: bool) -> None:
        """Solve the IK for ``pose`` on the copy, redraw the arm and the readouts (locked)."""
        result = self._ik.solve(pose, q_init=self._q)
        self._q = result.q
        self._target = pose
        self._reachable = result.success
        self._data.qpos[self._arm_qpos] = result.q
        mujoco.mj_kinematics(self.session.env.model, self._data)
        self.updates += 1
        with self._server_atomic():
            self._view.draw(self._data)
            if move_gizmo:
                self._gizmo.position, self._gizmo.wxyz = pose[:3], pose[3:]
            tip = geo.compose(pose, self._replacement_tip)
            self._tip.position = tip[:3]
            source_tip = geo.compose(
                self._active.attempted, self._source.tooltip_in_tcp(self._task)
            )
            distance, angle = geo.pose_distance(tip, source_tip)
            reach = (
                "reachable"
                if result.success
                else f"**unreachable**: the arm misses it by {result.position_error * 1e3:.1f} mm"
                f" / {math.degrees(result.rotation_error):.1f}°; move back or press Undo"
            )
            self._pose_text.content = (
                f"Tooltip to ghost tooltip: {float(distance) * 1e3:.1f} mm,"
                f" {math.degrees(float(angle)):.1f}° · pose {reach}\n\n"
                f"pose #{self.updates}: `{[float(v) for v in pose]}`"
            )

    def _reject(self, text: str) -> None:
        self.rejections += 1
        self._message.content = f"**Rejected** ({self.rejections}): {text}"

    # ------------------------------------------------------------------ page events

    def _answerable(self) -> bool:
        if self._active is None:
            self._reject("wait: the arm is moving (no keyframe is paused)")
            return False
        return True

    def _on_connect(self) -> None:
        with self._lock:
            if self._active is not None and self._shown_at is None:
                self._shown_at = time.monotonic()

    def _on_gizmo(self, event: viser.TransformControlsEvent) -> None:
        with self._lock:
            if not self._answerable():
                return
            try:
                pose = check_page_pose(event.target.position, event.target.wxyz)
            except PageInputError as error:
                self._reject(str(error))
                self._add_gizmo(self._target)  # its stored pose may be malformed too
                return
            self._inputs += 1
            self._set_target(pose, move_gizmo=False)

    def _on_nudge(self, button: Any) -> None:
        with self._lock:
            if not self._answerable():
                return
            try:
                pivot = geo.compose(self._target, self._replacement_tip)[:3]
                pose = nudged(self._target, str(button), pivot)
                check_page_pose(pose[:3], pose[3:])
            except PageInputError as error:
                self._reject(str(error))
                return
            self._inputs += 1
            self._set_target(pose, move_gizmo=True)

    def _on_typed(self, text: Any) -> None:
        with self._lock:
            if not text or not self._answerable():
                return
            try:
                pose = parse_pose_text(text)
            except PageInputError as error:
                self._reject(str(error))
                return
            self._inputs += 1
            self._set_target(pose, move_gizmo=True)

    def _on_reset(self) -> None:
        with self._lock:
            if self._answerable():
                self._set_target(self._active.attempted, move_gizmo=True)

    def _answer(self, answer: Correction | _Undo, text: str) -> None:
        """Hand ``answer`` to the waiting oracle and lock the page until the next keyframe."""
        self._active = None
        self._enable(False)
        self._message.content = text
        self._answers_queue.put((self._serial, answer))

    def _info(self) -> dict[str, Any]:
        shown = self._shown_at if self._shown_at is not None else time.monotonic()
        return {"seconds": round(time.monotonic() - shown, 3), "inputs": self._inputs}

    def _on_confirm(self) -> None:
        with self._lock:
            if not self._answerable():
                return
            if not self._reachable:
                self._reject("this pose is unreachable for the arm; move back or press Undo")
                return
            pose = self._target.copy()
            self._answer(Correction(pose, corrected=True, info=self._info()), "Confirmed; moving…")

    def _on_unchanged(self) -> None:
        with self._lock:
            if not self._answerable():
                return
            pose = self._active.attempted.copy()
            correction = Correction(pose, corrected=False, info=self._info())
            self._answer(correction, "Confirmed unchanged; moving…")

    def _on_undo(self) -> None:
        with self._lock:
            if not self._answerable():
                return
            if not self._answers:
                self._reject("nothing to undo: this is the first keyframe")
                return
            self._answer(UNDO, "Undoing the last confirmation; replaying…")

    # ------------------------------------------------------------------ partial matrix

    def _save_partial(self) -> None:
        """Save the answers so far atomically (or remove the file when there are none)."""
        assert self.partial is not None
        if not self._answers:
            self.partial.unlink(missing_ok=True)
            return
        session = self.session
        keyframes = [a.keyframe for a in self._answers]
        corrections = [a.correction for a in self._answers]
        CorrectionMatrix(
            np.array([k.attempted for k in keyframes]),
            np.array([c.pose for c in corrections]),
            task=session.task,
            source_tool=session.source_tool,
            replacement_tool=session.replacement_tool,
            keyframe_times=np.array([k.time for k in keyframes]),
            corrected_mask=np.array([c.corrected for c in corrections], dtype=bool),
            constraints=tuple(k.constraint for k in keyframes),
            teacher={
                **self.describe(),
                "partial": True,
                "keyframes": self._keyframes,
                "keyframe_info": [dict(c.info) for c in corrections],
            },
            seed=session.seed,
        ).save(self.partial)

    def _load_partial(self, session: TeachingSession) -> list[Correction]:
        """The answers of a partial matrix saved for this very session (or none)."""
        assert self.partial is not None
        if not self.partial.exists():
            return []
        saved = CorrectionMatrix.load(self.partial)
        plan = session.plan
        count = len(saved)
        mine = (session.task, session.source_tool, session.replacement_tool, session.seed)
        theirs = (saved.task, saved.source_tool, saved.replacement_tool, saved.seed)
        if (
            mine != theirs
            or count > len(plan.keyframe_times)
            or saved.keyframe_times is None
            or not np.allclose(saved.keyframe_times, plan.keyframe_times[:count])
            or not np.allclose(saved.original, plan.poses_at(plan.keyframe_times[:count]))
        ):
            raise ValueError(
                f"{self.partial} holds answers for another session (task, source, replacement,"
                f" seed = {theirs}, not {mine}, or another plan); remove it or choose another "
                "output file"
            )
        print(f"Resuming from {self.partial}: {count} of {len(plan.keyframe_times)} keyframes")
        info = saved.teacher.get("keyframe_info", [{}] * count)
        return [
            Correction(
                saved.corrected[i].copy(),
                corrected=bool(saved.corrected_mask[i]),
                info={**info[i], "resumed": True},
            )
            for i in range(count)
        ]


# ---------------------------------------------------------------------- command line


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """Command-line options (see ``tooltransfer-teach --help``)."""
    parser = argparse.ArgumentParser(
        prog="tooltransfer-teach",
        description="Correct a task's keyframes yourself in a web browser; saves the "
        "correction matrix (teacher 'person').",
    )
    parser.add_argument("--task", default=DEFAULT_TASK, help=f"default: {DEFAULT_TASK}")
    parser.add_argument(
        "--source", default=DEFAULT_SOURCE, help=f"tool of the demonstration ({DEFAULT_SOURCE})"
    )
    parser.add_argument(
        "--replacement", default=DEFAULT_REPLACEMENT, help=f"tool held ({DEFAULT_REPLACEMENT})"
    )
    parser.add_argument("--seed", type=int, default=0, help="episode seed (default 0)")
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help="matrix file (default: <task>_<source>_<replacement>_seed<seed>.npz, the grid's name)",
    )
    parser.add_argument(
        "--host", default=DEFAULT_HOST, help="address to listen on (default 127.0.0.1; others warn)"
    )
    parser.add_argument(
        "--port", type=int, default=DEFAULT_PORT, help=f"port (default {DEFAULT_PORT}; 0: any)"
    )
    return parser.parse_args(argv)


def check_port(host: str, port: int) -> None:
    """Refuse a port that another program listens on (viser would silently take the next one)."""
    if not 0 <= port <= 65535:
        raise ValueError(f"--port must be in 0..65535; got {port}")
    if port == 0:
        return
    try:
        with socket.create_server((host, port)):
            pass
    except OSError as error:
        raise ValueError(
            f"--port {port} on {host} is not free ({error.strerror or error}): another program "
            "(another tooltransfer-teach?) listens there; stop it, or pass another --port "
            "(0: any free port)"
        ) from None


def check_args(args: argparse.Namespace) -> tuple[str, str, str, Path]:
    """Every option checked before any work: the task, the tools and the matrix file.

    Raises:
        ValueError: an unknown task or tool (listing the valid ones), a seed < 0, an ``--out``
            whose folder is missing or not writable, or a ``--port`` that is taken.
    """
    task = check_choice("task", args.task, tasks.names())
    source, replacement = tools.get(args.source).name, tools.get(args.replacement).name
    check_seed(args.seed)
    # The grid's name for this unit's matrix: it can be dropped into a results directory.
    out = args.out or Path(matrix_file_name(task, source, replacement, args.seed))
    check_output_file(out)
    check_port(args.host, args.port)
    return task, source, replacement, out


def run(args: argparse.Namespace) -> Path:
    """One correction session as the command line describes it; return the matrix's path."""
    task, source, replacement, out = check_args(args)
    # Same plan and episode as the benchmark grid's unit (randomized layout, this seed).
    plan = task_model(demonstrate(task, source, args.seed)).plan()
    env = ToolTransferEnv(task=task, tool=replacement, control_mode="ee_pose")
    teacher = BrowserTeacher(args.host, args.port, partial_path(out))
    print(
        f"Session: task {task}, source tool {source}, replacement tool {replacement}, "
        f"seed {args.seed}, {len(plan.keyframe_times)} keyframes → {out}",
        flush=True,
    )
    oracle = CorrectionOracle(env, source, teacher)
    try:
        matrix = oracle.collect(plan, seed=args.seed)
        matrix.save(out)
        partial_path(out).unlink(missing_ok=True)
        teacher.finish(f"Saved `{out}`.")
        time.sleep(FINISH_GRACE)  # let the page show it before the server stops
        seconds = [info["seconds"] for info in matrix.teacher["keyframe_info"]]
        print(
            f"Saved {out}: {len(matrix)} keyframes, {int(matrix.corrected_mask.sum())} corrected,"
            f" {int((~matrix.reachable).sum())} unreachable; seconds per keyframe {seconds}",
            flush=True,
        )
    finally:
        teacher.close()
        oracle.close()
    return out


def main(argv: list[str] | None = None) -> None:
    """Entry point of ``tooltransfer-teach``."""
    args = parse_args(argv)
    try:
        check_args(args)
    except ValueError as error:  # before any work or serving
        print(f"tooltransfer-teach: error: {error}", file=sys.stderr)
        raise SystemExit(2) from None
    try:
        run(args)
    except (ValueError, KeyError, RuntimeError) as error:  # RuntimeError: e.g. the undo limit
        sys.exit(f"tooltransfer-teach: {error}")
    except KeyboardInterrupt:
        sys.exit("tooltransfer-teach: stopped; the answers so far are in the .partial.npz file")


if __name__ == "__main__":
    main()
