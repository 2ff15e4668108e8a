"""``ToolTransferEnv``: a Jaco2 arm holding a tool performs hooking, sweeping or hammering."""

from __future__ import annotations

import copy
import functools
import math
import os
import subprocess
import sys
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from tooltransfer_env import tasks, tools
from tooltransfer_env.envs import scene as scenes
from tooltransfer_env.envs.contacts import ContactAttribution
from tooltransfer_env.geometry import Array
from tooltransfer_env.robot.kinematics import pose_by_id
from tooltransfer_env.robot.tracking import TrackingIK, as_index
from tooltransfer_env.tasks.base import REWARD_TERMS, Layout, Metric
from tooltransfer_env.validation import check_choice

CONTROL_MODES = ("ee_delta", "ee_pose", "joint")
OBS_MODES = ("state", "pixels", "both")
RENDER_MODES = ("human", "rgb_array", "depth_array")

DEFAULT_FRAME_SKIP = 10
"""Physics steps (2 ms each) per env step by default: 50 Hz control."""
MAX_FRAME_SKIP = 1000
"""At most this many physics steps (2 s) per env step: beyond it one step would crawl."""
DELTA_POSITION = 0.01
"""TCP target translation (m) per step of a full-scale ``ee_delta`` action."""
DELTA_ROTATION = 0.05
"""TCP target rotation (rad) per step of a full-scale ``ee_delta`` action."""
WORKSPACE_LOW = (0.15, -0.45, 0.0)
"""Lower corner (m) of the box the TCP target is kept in (``ee_pose``, ``ee_delta``)."""
WORKSPACE_HIGH = (0.85, 0.45, 0.7)
"""Upper corner (m) of that box."""
CONTINUOUS_JOINT_SPAN = np.pi
"""``joint`` mode: a continuous joint's target range is ``home ± CONTINUOUS_JOINT_SPAN``."""
_ARM_JOINTS = 7
_MIN_QUAT_NORM = 1e-6


class RenderError(RuntimeError):
    """Rendering needs an OpenGL context (a display, or ``MUJOCO_GL=egl``) this process lacks."""


_HEADLESS_HINT = (
    "headless, set MUJOCO_GL=egl in the environment before Python starts (mujoco reads it "
    "on import), e.g. `MUJOCO_GL=egl python ...`, and use render_mode='rgb_array'"
)


def _headless_hint(render_mode: str | None = None) -> str:
    """What to do without a display, for the ``MUJOCO_GL`` this process was started with."""
    backend = os.environ.get("MUJOCO_GL")
    if render_mode == "human" and backend in ("egl", "osmesa"):
        return (
            f"MUJOCO_GL={backend} renders offscreen only and opens no window: use "
            "render_mode='rgb_array'; gymnasium's check_env tries every render mode the env "
            "lists, so headless call check_env(env, skip_render_check=True)"
        )
    if backend == "glfw":
        return (
            "MUJOCO_GL is set to 'glfw', which needs a display; headless, set MUJOCO_GL=egl "
            "instead before Python starts, e.g. `MUJOCO_GL=egl python ...`, and use "
            "render_mode='rgb_array'"
        )
    return _HEADLESS_HINT


def _given(value: Any) -> str:
    return f"{value!r} ({type(value).__name__})"


def _check_int(name: str, value: Any, low: int, high: int | None, extra: str = "") -> None:
    is_int = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    if not is_int or value < low or (high is not None and value > high):
        bounds = f">= {low}" if high is None else f"in [{low}, {high}]"
        raise ValueError(
            f"{name} must be an integer {bounds}{' ' + extra if extra else ''}; got {_given(value)}"
        )


def _check_bool(name: str, value: Any) -> None:
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be True or False; got {_given(value)}")


def _has_display() -> bool:
    return not sys.platform.startswith("linux") or bool(
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    )


@functools.cache
def _glfw_works() -> bool:
    """Whether GLFW can open a window here; asked in a child process.

    GLFW failing inside MuJoCo's viewer ends the process instead of raising.
    """
    probe = "import glfw, sys; sys.exit(0 if glfw.init() else 1)"
    try:
        return (
            subprocess.run(
                [sys.executable, "-c", probe], capture_output=True, timeout=30
            ).returncode
            == 0
        )
    except (OSError, subprocess.TimeoutExpired):
        return False


def check_rendering(render_mode: str | None, obs_mode: str) -> None:
    """Raise :class:`RenderError` if these modes need an OpenGL context this process lacks.

    Checked before any context is made: without a display, MuJoCo's GLFW backend fails with
    a ``FatalError`` that does not say what to do, and its viewer ends the process.
    """
    if render_mode == "human" and not (_has_display() and _glfw_works()):
        raise RenderError(
            "render_mode='human' opens a MuJoCo viewer window, but there is no usable display "
            f"(DISPLAY={os.environ.get('DISPLAY', '')!r}); {_headless_hint(render_mode)}"
        )
    offscreen = obs_mode != "state" or render_mode in ("rgb_array", "depth_array")
    context = getattr(mujoco, "GLContext", None)
    if offscreen and context is None:
        raise RenderError(
            f"mujoco was imported with rendering disabled "
            f"(MUJOCO_GL={os.environ.get('MUJOCO_GL')!r}); {_headless_hint()}"
        )
    if offscreen and context.__module__.endswith("glfw") and not _has_display():
        backend = os.environ.get("MUJOCO_GL")
        which = "its default (GLFW)" if backend is None else f"MUJOCO_GL={backend!r}"
        raise RenderError(
            f"obs_mode={obs_mode!r} / render_mode={render_mode!r} render images, but "
            f"{'MUJOCO_GL is not set and ' if backend is None else ''}there is no display for "
            f"{which}; {_headless_hint()}"
        )


class ToolTransferEnv(gym.Env):
    """A Kinova Jaco2 holding a tool hooks a box, sweeps pom-poms or hammers a peg.

    The simulation of the tasks of Fitzgerald et al., "Human-guided Trajectory Adaptation for
    Tool Transfer" (AAMAS 2019): a 7-DOF Jaco2 with a parallel gripper stands on a table and
    holds one tool rigidly (paintbrush, hammer, spatula, mug, scrub-brush, or any registered user
    tool). The tool touches the task objects through MuJoCo contacts; scores are read from the
    simulated world.

    ## Tasks

    | task     | objects                               | ``info["score"]``     | ``performance``  |
    |----------|---------------------------------------|-----------------------|------------------|
    | "hook"   | 8×12×6 cm box at x 0.66 m (free body),| box's closest edge to | ``1 − d/d₀``,    |
    |          | target mark at x 0.45 m               | the target, cm        | clipped to [0, 1]|
    | "sweep"  | 8×22×8 cm yellow box (static, turned  | pom-poms no longer on | swept / 10       |
    |          | 30°), 10 soft pom-poms (r 1.2 cm, 2 g)| the box top           |                  |
    | "hammer" | peg on a slide joint in a holder,     | depth pressed, mm     | 1 if pressed     |
    |          | held by 15 N friction, 30 mm travel   |                       | lower by > 1 mm  |

    The hammer's ``performance`` is the paper's binary metric (also ``info["pressed"]``); the
    graded depth / 30 mm is ``info["depth_fraction"]``.

    ## Action space

    ``control_mode="ee_delta"`` - ``Box(-1, 1, (6,), float64)``, a change of the TCP *target*
    (not of the measured TCP), in the world frame; the target is solved by IK every step:

    | index | action                      | scale (per step)           |
    |-------|-----------------------------|----------------------------|
    | 0-2   | target translation x, y, z  | ``DELTA_POSITION`` = 1 cm  |
    | 3-5   | target rotation vector      | ``DELTA_ROTATION`` = 0.05 rad |

    ``control_mode="ee_pose"`` - ``Box((7,), float64)``: the absolute TCP target
    ``[x, y, z, qw, qx, qy, qz]`` in the world (site ``tcp``); position within
    ``WORKSPACE_LOW..WORKSPACE_HIGH`` m, quaternion components in [-1, 1] (normalized here; a
    zero quaternion is an error). This mode executes planned keyframe trajectories.

    ``control_mode="joint"`` - ``Box((7,), float64)``: position targets (rad) of
    ``joint_1..joint_7``; limited joints within their limits, continuous joints within
    ``home ± π``.

    Out-of-range actions are **clipped** to the space; NaN or inf raise ``ValueError``. In the
    ee modes the TCP target is also kept inside the workspace box. The gripper stays closed on
    the tool's handle.

    ## Observation space

    ``obs_mode="state"`` - ``Box(-inf, inf, (21 + n,), float64)``:

    | index    | observation                                | unit   | MuJoCo name           |
    |----------|--------------------------------------------|--------|-----------------------|
    | 0-6      | arm joint positions                        | rad    | ``joint_1..joint_7``  |
    | 7-13     | arm joint velocities                       | rad/s  | ``joint_1..joint_7``  |
    | 14-16    | TCP position                               | m      | site ``tcp``          |
    | 17-20    | TCP orientation quaternion (w, x, y, z)    | -      | site ``tcp``          |
    | 21-27    | hook: box position and quaternion          | m, -   | ``hook/box_joint``    |
    | 21-50    | sweep: pom-pom centres (x, y, z) × 10      | m      | ``sweep/pompom_i_joint`` |
    | 21-25    | hammer: peg top x, y, z; depth; depth rate | m, m/s | ``hammer/peg_slide``  |

    ``obs_mode="pixels"`` - ``Box(0, 255, (height, width, 3), uint8)`` from ``camera``;
    ``obs_mode="both"`` - ``Dict(state=..., pixels=...)``. The tooltip pose is not observed
    (the robot does not know where its tooltip is; it is in ``info`` for analysis only).

    ## Rewards

    A dense shaped reward ``performance·p·w − reach·(d + aim·ℓ·θ) + success·[success]``
    (weights in the task configuration's ``reward``), where:

    - ``p`` is the normalized performance; for the hammer the graded depth fraction, so a
      partial press earns reward although its performance is 0 or 1;
    - ``w`` is the episode's ``working_contact_share`` (see *Who moved the task objects*): the
      objects' progress pays only as far as the tool's working face made it, so a box dragged
      by the wrist, pom-poms pushed off by the gripper or a peg pressed by the fingers or the
      tool's side earn nothing;
    - ``d`` is the distance (m) from the task tooltip to the task's focus point (behind the
      box; the pom-poms still on top; the peg top);
    - ``θ`` is the angle (rad) between the tooltip's working normal (its +z) and the direction
      the task works along (hook: the pull towards the robot; sweep: the stroke; hammer:
      down), and ``ℓ`` the tooltip's distance (m) from the TCP: turning the tool by ``θ``
      moves the tooltip by up to ``ℓ·θ``, so ``aim = 1`` prices a wrongly faced tooltip like
      that much distance;
    - ``[success]`` is ``info["success"]`` (see *Success*).

    Without ``w``, PPO learns to move the objects with the arm and the tool's other surfaces;
    without the aim term, it reaches the hook's focus point with the working face turned away
    and never pulls (``benchmarks/studies/rl_baselines``). The terms are in
    ``info["reward_performance"]``, ``info["reward_reach"]``, ``info["reward_aim"]`` and
    ``info["reward_success"]`` and sum to the reward.

    ## Who moved the task objects

    Every step the env reads the MuJoCo contacts between the task's objects - hook: the box;
    sweep: the ten pom-poms; hammer: the peg - and the tool's geoms or the robot's own geoms
    (base, links, gripper, fingers: the rest of the arm's kinematic tree), and sums their
    normal force × the control period (``tooltransfer_env.envs.contacts``; contacts of the
    state after each step, i.e. sampled at the control rate). Contacts with the table, the
    sweep box, the holder or another pom-pom count for neither: they are how the objects
    rest, not who moves them. Only the tool or the robot acts on the objects, so these
    impulses say who did the task. Cumulative over the episode, in ``info``:

    - ``tool_contact_share``: the tool's impulse over tool + robot (``None`` before any
      contact);
    - ``working_contact_share``: the part of the tool's impulse whose force on the object
      points within 45° of the task tooltip's working normal (its +z: the hammer's press
      down, the sweep's stroke, the hook's pull), over tool + robot (0 before any contact):
      the tool used the way the task uses it, not shoved sideways or with its handle;
    - ``tool_contact_impulse``, ``robot_contact_impulse`` (N s), ``tool_contact_steps``,
      ``robot_contact_steps`` (steps with a contact of positive force).

    ## Success

    ``info["success"]`` needs the task done *and* done with the tool: the state's criterion
    and ``working_contact_share >= WORKING_SHARE_THRESHOLD`` (0.5: most of the work on the
    objects was the tool's working face; every built-in tool's own plan measures 0.69-1.0).

    | task     | state's criterion                    | why                                  |
    |----------|--------------------------------------|--------------------------------------|
    | "hook"   | ``performance >= 0.85``              | paper Fig. 8's threshold             |
    | "sweep"  | ``performance >= 0.85`` (≥ 9 of 10)  | paper Fig. 8's threshold             |
    | "hammer" | ``depth_fraction >= 0.85`` (25.5 mm) | the binary "pressed > 1 mm" is met   |
    |          |                                      | by a bump; 0.85 of the graded depth  |
    |          |                                      | is a press (own plans: 30 mm)        |

    With v0's success (``performance >= 0.85``) a random policy (``action_space.sample()``,
    seeds 100-119) succeeded in up to 40 % of the episodes (Hammer-Hammer; Sweep-Spatula 15 %):
    pom-poms pushed off by the wrist, the peg pressed by the fingers, or by a tool shoved down
    at ~50° to its face. The ``performance`` (the paper's metric, the grid's published
    column) is unchanged.
    ``benchmarks/studies/random_policy`` prints the random policy's rates.

    ## Starting state

    The arm at its ``home`` keyframe with the fingers on the handle; the objects at the task's
    nominal layout plus seeded uniform noise (``randomize=True``: box ±1 cm / ±5°, pom-poms ±3 mm,
    holder ±5 mm) or exactly at it (``randomize=False``, the paper's fixed reset). The layout is
    ``env.unwrapped.layout``.

    ## Episode end

    The tasks have no terminal state: ``terminated`` is always false. Truncation comes from the
    ``TimeLimit`` that ``gymnasium.make`` adds (hook 750 steps = 15 s, sweep 1000 = 20 s, hammer
    500 = 10 s at the default frame skip) or, when the env is built directly, after
    ``max_episode_steps`` steps if given.

    ## Info

    ``score``, ``performance``, ``success`` (see *Success*), the task's extras
    (hook ``initial_distance_cm``; hammer ``pressed``, ``depth_fraction``), the contact
    attribution (see *Who moved the task objects*), ``reward_<term>``, ``tooltip_position``.

    ## Arguments

    - ``task``: ``"hook"``, ``"sweep"``, ``"hammer"`` or a ``tasks.Task`` configuration.
    - ``tool``: any registered tool name (``tooltransfer_env.tools.names()``).
    - ``control_mode``: ``"ee_delta"`` (default), ``"ee_pose"`` or ``"joint"``.
    - ``obs_mode``: ``"state"`` (default), ``"pixels"`` or ``"both"``.
    - ``render_mode``: ``None``, ``"human"`` (MuJoCo viewer), ``"rgb_array"``, ``"depth_array"``
      (metres); headless with ``MUJOCO_GL=egl``.
    - ``camera``: name of a camera of the scene (default ``"workspace"``).
    - ``width``, ``height``: image size (pixels, at most ``scene.MAX_RENDER_SIZE``).
    - ``frame_skip``: physics steps (2 ms each) per env step, 1..``MAX_FRAME_SKIP`` (1000);
      default 10 → 50 Hz control.
    - ``randomize``: seeded object placement noise at reset (default true); a bool.
    - ``max_episode_steps``: truncate after this many steps (direct construction only).
    - ``fast_render``: shadows, reflections and multisampling off (default true; a 224² frame
      costs 5-25× less).

    Invalid arguments raise ``ValueError`` (wrong type or value: the message says what was
    given and what is valid); rendering that needs an OpenGL context this process cannot
    have (no display and no ``MUJOCO_GL=egl``) raises :class:`RenderError` at construction.

    ## Version history

    - v0: initial release (unreleased development series: changes are listed here and keep
      the id until the first published release).
    - v0, tools and metrics after the paper: the hammer's ``performance`` is the
      paper's binary "pressed any lower" (was depth / 30 mm, now ``info["depth_fraction"]``
      and the reward's performance term); the built-in tools' tooltips follow real use
      (tools.designs): the spatula hooks with its blade's front, mid-width (was a corner);
      tooltip names of the paintbrush, spatula and scrub-brush say which face works.
    - v0, argument checks: invalid arguments that were once accepted
      (``randomize="no"``, ``frame_skip=10**9`` or ``"10"``, a ``None`` action, a task-tool id
      given another ``tool=``) are rejected, and rendering without a display raises instead
      of crashing; every valid call behaves as before.
    - v1: success a learner must earn. ``info["success"]`` and the reward's success term
      need the tool's working face to have done most of the work on the task objects
      (``working_contact_share >= 0.5``), and the hammer's success is a press to 0.85 of the
      travel (was: ``performance >= 0.85``, i.e. pressed > 1 mm). New ``info`` entries:
      ``tool_contact_share``, ``working_contact_share``, ``tool_contact_impulse``,
      ``robot_contact_impulse``, ``tool_contact_steps``, ``robot_contact_steps``.
      ``score``, ``performance``, observations, actions and the other reward terms are as in
      v0. The ``-v0`` ids are no longer registered.
    - v2: a reward for work done with the tool. The reward's performance term is multiplied
      by ``working_contact_share``, and a new aim term (``info["reward_aim"]``) prices the
      angle between the tooltip's working normal and the task's direction. ``success``,
      ``performance``, observations, actions and the other reward terms are as in v1. The
      ``-v1`` ids are no longer registered.
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 50}  # noqa: RUF012

    def __init__(
        self,
        task: str | tasks.Task = "sweep",
        tool: str = "paintbrush",
        control_mode: str = "ee_delta",
        obs_mode: str = "state",
        render_mode: str | None = None,
        camera: str = "workspace",
        width: int = 224,
        height: int = 224,
        frame_skip: int = DEFAULT_FRAME_SKIP,
        randomize: bool = True,
        max_episode_steps: int | None = None,
        fast_render: bool = True,
    ) -> None:
        self._arguments = dict(
            task=task,
            tool=tool,
            control_mode=control_mode,
            obs_mode=obs_mode,
            render_mode=render_mode,
            camera=camera,
            width=width,
            height=height,
            frame_skip=frame_skip,
            randomize=randomize,
            max_episode_steps=max_episode_steps,
            fast_render=fast_render,
        )
        self.control_mode = check_choice("control mode", control_mode, CONTROL_MODES)
        self.obs_mode = check_choice("observation mode", obs_mode, OBS_MODES)
        if render_mode is not None:
            check_choice("render mode", render_mode, RENDER_MODES)
        self.render_mode = render_mode
        _check_int("frame_skip", frame_skip, 1, MAX_FRAME_SKIP)
        _check_int("width", width, 1, scenes.MAX_RENDER_SIZE)
        _check_int("height", height, 1, scenes.MAX_RENDER_SIZE)
        if max_episode_steps is not None:
            _check_int("max_episode_steps", max_episode_steps, 1, None, "or None")
        _check_bool("randomize", randomize)
        _check_bool("fast_render", fast_render)
        if not isinstance(tool, str):
            raise ValueError(
                f"tool must be a tool name (str); got {_given(tool)}; "
                f"valid tools: {', '.join(tools.names())}"
            )
        if not isinstance(task, (str, tasks.Task)):
            raise ValueError(
                f"task must be a task name (str) or a tasks.Task; got {_given(task)}; "
                f"valid tasks: {', '.join(tasks.names())}"
            )
        check_rendering(render_mode, obs_mode)

        configuration = tasks.make(task)
        self.task = configuration if randomize else configuration.fixed()
        self.scene = scenes.scene(self.task, tool)
        self._lever = float(np.linalg.norm(self.scene.tool.tooltip_in_tcp(self.task.name)[:3]))
        self.model = self.scene.model
        self.data = mujoco.MjData(self.model)
        cameras = [self.model.camera(i).name for i in range(self.model.ncam)]
        self.camera = check_choice("camera", camera, cameras)
        self.width, self.height = int(width), int(height)
        self.frame_skip = int(frame_skip)
        self.max_episode_steps = max_episode_steps
        self.fast_render = fast_render
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.dt)}

        arm = self.scene.arm
        self._arm = arm
        self._ik = TrackingIK(self.model, arm)
        tool_body = mujoco.mj_name2id(
            self.model, mujoco.mjtObj.mjOBJ_BODY, tools.tool_body_name(self.scene.tool)
        )
        self._contacts = ContactAttribution(
            self.model,
            self.scene.objects.object_geoms,
            tool_body,
            arm.base_body,
            self.scene.tooltip_site,
        )
        self._actuators = as_index(arm.actuators)  # slices where consecutive: cheaper per step
        self._arm_qpos, self._arm_dof = as_index(arm.qpos), as_index(arm.dof)
        self._workspace_low = np.array(WORKSPACE_LOW)
        self._workspace_high = np.array(WORKSPACE_HIGH)
        self.action_space = self._make_action_space()
        self._action_low, self._action_high = self.action_space.low, self.action_space.high
        self.observation_space = self._make_observation_space()
        self._state = np.zeros(self._state_size())
        self._rotation = np.zeros(4)

        self.layout: Layout = self.task.nominal_layout()
        self._q_command = arm.home_qpos.copy()
        self._target = self.scene.home_tcp.copy()
        self._steps = 0
        self._renderers: dict[str, mujoco.Renderer] = {}
        self._viewer = None
        scenes.reset_data(self.scene, self.data, self.layout)

    @property
    def dt(self) -> float:
        """Control period (s): ``frame_skip`` physics steps."""
        return self.model.opt.timestep * self.frame_skip

    def _make_action_space(self) -> spaces.Box:
        if self.control_mode == "ee_delta":
            return spaces.Box(-1.0, 1.0, (6,), np.float64)
        if self.control_mode == "ee_pose":
            low = np.concatenate([self._workspace_low, -np.ones(4)])
            high = np.concatenate([self._workspace_high, np.ones(4)])
            return spaces.Box(low, high, dtype=np.float64)
        arm = self._arm
        low = np.where(arm.limited, arm.ranges[:, 0], arm.home_qpos - CONTINUOUS_JOINT_SPAN)
        high = np.where(arm.limited, arm.ranges[:, 1], arm.home_qpos + CONTINUOUS_JOINT_SPAN)
        return spaces.Box(low, high, dtype=np.float64)

    def _state_size(self) -> int:
        return 3 * _ARM_JOINTS + len(self.scene.objects.observation_labels)

    def _make_observation_space(self) -> spaces.Space:
        state = spaces.Box(-np.inf, np.inf, (self._state_size(),), np.float64)
        pixels = spaces.Box(0, 255, (self.height, self.width, 3), np.uint8)
        if self.obs_mode == "state":
            return state
        if self.obs_mode == "pixels":
            return pixels
        return spaces.Dict({"state": state, "pixels": pixels})

    # -- simulation -----------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Arm at ``home``, objects at a seeded layout (see the class docstring)."""
        super().reset(seed=seed)
        self.layout = self.task.sample_layout(self.np_random)
        scenes.reset_data(self.scene, self.data, self.layout)
        self._q_command = self._arm.home_qpos.copy()
        self._target = self.scene.home_tcp.copy()
        self._steps = 0
        self._contacts.reset()
        metric = self.scene.objects.metric(self.data, self.layout)
        terms = self._reward_terms(metric)
        if self.render_mode == "human":
            self.render()
        return self._observation(), self._info(metric, terms)

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """Apply ``action`` (clipped to the action space), run ``frame_skip`` physics steps."""
        if action is None:
            raise ValueError(f"action is None; step() needs {self._expected_action()}")
        try:
            action = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError) as error:
            raise ValueError(
                f"action must be {self._expected_action()}; got {_given(action)}"
            ) from error
        if action.shape != self._action_low.shape:
            raise ValueError(f"action must be {self._expected_action()}; got shape {action.shape}")
        if not np.isfinite(action).all():
            raise ValueError(f"action contains NaN or inf: {action}")
        action = np.minimum(np.maximum(action, self._action_low), self._action_high)
        self._command(action)
        self.data.ctrl[self._actuators] = self._q_command
        mujoco.mj_step(self.model, self.data, self.frame_skip)
        self._contacts.accumulate(self.data, self.dt)
        mujoco.mj_kinematics(self.model, self.data)  # observe poses of the new state
        self._steps += 1
        metric = self.scene.objects.metric(self.data, self.layout)
        terms = self._reward_terms(metric)
        truncated = self.max_episode_steps is not None and self._steps >= self.max_episode_steps
        if self.render_mode == "human":
            self.render()
        return self._observation(), sum(terms.values()), False, truncated, self._info(metric, terms)

    def follow_targets(self, targets: Any) -> tuple[int, bool, dict[str, Any]]:
        """Step through ``(N, 7)`` ``ee_pose`` targets; observe only after the last one.

        The same commands and physics as one :meth:`step` per target (stopping at
        ``max_episode_steps``), without the per-step observation, reward and metric that
        nobody reads when only the end is scored (``execute_plan``).  Returns the steps
        taken, whether the episode limit cut the targets short, and the last step's info.
        """
        if self.control_mode != "ee_pose":
            raise ValueError(
                f"follow_targets needs control_mode='ee_pose'; got {self.control_mode!r}"
            )
        targets = np.asarray(targets, dtype=np.float64)
        if targets.ndim != 2 or targets.shape[1:] != self._action_low.shape:
            raise ValueError(f"targets must have shape (N, 7); got {targets.shape}")
        if not np.isfinite(targets).all():
            raise ValueError("targets contain NaN or inf")
        truncated = False
        if self.max_episode_steps is not None:
            left = max(self.max_episode_steps - self._steps, 0)
            truncated, targets = len(targets) >= left, targets[:left]
        for action in np.minimum(np.maximum(targets, self._action_low), self._action_high):
            self._command(action)
            self.data.ctrl[self._actuators] = self._q_command
            mujoco.mj_step(self.model, self.data, self.frame_skip)
            self._contacts.accumulate(self.data, self.dt)
            self._steps += 1
        mujoco.mj_kinematics(self.model, self.data)
        metric = self.scene.objects.metric(self.data, self.layout)
        return len(targets), truncated, self._info(metric, self._reward_terms(metric))

    def _expected_action(self) -> str:
        return f"an array of shape {self.action_space.shape} for control mode {self.control_mode!r}"

    def _command(self, action: Array) -> None:
        """Turn an (already clipped) action into the arm's joint targets."""
        if self.control_mode == "joint":
            self._q_command = action
            return
        if self.control_mode == "ee_pose":
            norm = math.sqrt(action[3:] @ action[3:])
            if norm < _MIN_QUAT_NORM:
                raise ValueError(f"ee_pose action has a zero quaternion: {action[3:]}")
            target = action.copy()
            target[3:] /= norm
        else:
            target = self._target.copy()
            target[:3] += DELTA_POSITION * action[:3]
            rotation = DELTA_ROTATION * action[3:]
            angle = math.sqrt(rotation @ rotation)
            if angle > 0.0:  # world-frame rotation: target ← exp(rotation) ⊗ target
                mujoco.mju_axisAngle2Quat(self._rotation, rotation / angle, angle)
                mujoco.mju_mulQuat(target[3:], self._rotation, self._target[3:])
                mujoco.mju_normalize4(target[3:])
        np.maximum(target[:3], self._workspace_low, out=target[:3])
        np.minimum(target[:3], self._workspace_high, out=target[:3])
        self._target = target
        self._q_command = self._ik.solve(target, self._q_command)

    def _success(self, metric: Metric) -> bool:
        return bool(self.scene.objects.success(metric, self._contacts.working_share))

    def _reward_terms(self, metric: Metric) -> dict[str, float]:
        site = self.scene.tooltip_site
        return self.scene.objects.reward_terms(
            self.data,
            self.layout,
            self.data.site_xpos[site],
            metric,
            self._contacts.working_share,
            self.data.site_xmat[site][2::3],
            self._lever,
        )

    def tcp_pose(self) -> Array:
        """World pose of the TCP (the paper's end-effector pose) in the current state."""
        return pose_by_id(self.data, "site", self._arm.tcp_site)

    def _observation(self) -> Any:
        if self.obs_mode == "pixels":
            return self._pixels()
        arm, data, state = self._arm, self.data, self._state
        state[:_ARM_JOINTS] = data.qpos[self._arm_qpos]
        state[_ARM_JOINTS : 2 * _ARM_JOINTS] = data.qvel[self._arm_dof]
        state[2 * _ARM_JOINTS : 2 * _ARM_JOINTS + 3] = data.site_xpos[arm.tcp_site]
        mujoco.mju_mat2Quat(
            state[2 * _ARM_JOINTS + 3 : 3 * _ARM_JOINTS], data.site_xmat[arm.tcp_site]
        )
        state[3 * _ARM_JOINTS :] = self.scene.objects.observation(data)
        state = state.copy()  # observations never share memory
        if self.obs_mode == "state":
            return state
        return {"state": state, "pixels": self._pixels()}

    def _info(self, metric: Metric, terms: dict[str, float]) -> dict[str, Any]:
        info: dict[str, Any] = {
            "score": metric.score,
            "performance": metric.performance,
            "success": self._success(metric),
            **metric.extras,
            **self._contacts.info(),
            "tooltip_position": self.data.site_xpos[self.scene.tooltip_site].copy(),
        }
        for name in REWARD_TERMS:
            info[f"reward_{name}"] = terms[name]
        return info

    # -- rendering ------------------------------------------------------------------------

    def _renderer(self, kind: str) -> mujoco.Renderer:
        """The offscreen renderer for ``kind`` (``"rgb"`` or ``"depth"``), made on first use."""
        if kind not in self._renderers:
            model = self.model
            if not self.fast_render:
                model = copy.copy(self.model)  # the shared model stays without multisampling
                model.vis.quality.offsamples = 4
            try:
                renderer = mujoco.Renderer(model, self.height, self.width)
            except mujoco.FatalError as error:
                raise RenderError(
                    f"cannot make an OpenGL context: {error}; {_headless_hint()}"
                ) from error
            if self.fast_render:
                renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
                renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
            if kind == "depth":
                renderer.enable_depth_rendering()
            self._renderers[kind] = renderer
        return self._renderers[kind]

    def _pixels(self) -> Array:
        renderer = self._renderer("rgb")
        renderer.update_scene(self.data, camera=self.camera)
        return renderer.render()

    def render(self) -> Array | None:
        """An RGB image (uint8), a depth image (float32, m) or a viewer update (``human``)."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; set one when making the env")
            return None
        if self.render_mode == "human":
            if self._viewer is None:
                import mujoco.viewer  # a GUI dependency only this mode needs

                self._viewer = mujoco.viewer.launch_passive(self.model, self.data)
            self._viewer.sync()
            return None
        if self.render_mode == "rgb_array":
            return self._pixels()
        renderer = self._renderer("depth")
        renderer.update_scene(self.data, camera=self.camera)
        return renderer.render()

    def close(self) -> None:
        """Release the renderers and the viewer."""
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None

    # -- pickling ---------------------------------------------------------------------------

    def __getstate__(self) -> dict[str, Any]:
        """Constructor arguments plus the simulation, RNG and controller state."""
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        physics = np.empty(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, self.data, physics, spec)
        return {
            "arguments": self._arguments,
            "physics": physics,
            "rng": None if self._np_random is None else self._np_random.bit_generator.state,
            "rng_seed": self._np_random_seed,
            "layout": self.layout,
            "q_command": self._q_command,
            "target": self._target,
            "steps": self._steps,
            "contacts": self._contacts.state(),
        }

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Rebuild from the arguments (the model comes from the cache), then restore the state."""
        self.__init__(**state["arguments"])
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        mujoco.mj_setState(self.model, self.data, state["physics"], spec)
        mujoco.mj_forward(self.model, self.data)
        if state["rng"] is not None:
            self._np_random = np.random.Generator(np.random.PCG64())
            self._np_random.bit_generator.state = state["rng"]
            self._np_random_seed = state["rng_seed"]
        self.layout = state["layout"]
        self._q_command = state["q_command"].copy()
        self._target = state["target"].copy()
        self._steps = state["steps"]
        self._contacts.set_state(state["contacts"])
