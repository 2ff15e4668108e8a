"""Vectorizing across tasks: one observation layout for envs whose state sizes differ.

Each task observes its own objects (hook 28 state entries, sweep 51, hammer 26), so Gymnasium's
vector envs, which stack observations of one space, cannot mix tasks as they are.
:class:`CommonObservation` gives every env the same space: the state zero-padded to a common
size, followed by a one-hot of the env's task among the tasks of the batch.
:func:`make_multitask_vec` builds such a batch::

    from tooltransfer_env.envs.multitask import make_multitask_vec

    envs = make_multitask_vec(
        [
            {"id": "ToolTransfer/Hook-v2", "tool": "mug"},
            {"id": "ToolTransfer/Sweep-v2", "tool": "mug"},
        ]
    )
    observations, infos = envs.reset(seed=0)  # shape (2, 51 + 2)

Only ``obs_mode="state"`` can be padded; all envs of a batch need the same ``control_mode``
(one action space).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces


class CommonObservation(gym.ObservationWrapper):
    """The state observation zero-padded to ``size``, then a one-hot of ``task`` in ``tasks``.

    Args:
        env: a ToolTransfer env with ``obs_mode="state"``.
        size: the padded state size (at least the env's own).
        tasks: the task names of the batch, in one-hot order.
    """

    def __init__(self, env: gym.Env, size: int, tasks: Sequence[str]) -> None:
        super().__init__(env)
        space = env.observation_space
        if not isinstance(space, spaces.Box) or len(space.shape) != 1:
            raise ValueError(
                "CommonObservation pads flat state observations; build the env with "
                f"obs_mode='state' (got observation space {space})"
            )
        task = env.unwrapped.task.name
        if task not in tasks:
            raise ValueError(f"the env's task {task!r} is not among the batch's tasks {tasks}")
        if size < space.shape[0]:
            raise ValueError(f"size {size} is smaller than the env's state size {space.shape[0]}")
        self._state_size = space.shape[0]
        self._tail = np.zeros(size - space.shape[0] + len(tasks))
        self._tail[size - space.shape[0] + list(tasks).index(task)] = 1.0
        self.observation_space = spaces.Box(-np.inf, np.inf, (size + len(tasks),), np.float64)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        """The padded observation with the task's one-hot."""
        return np.concatenate([observation, self._tail])


def _make(spec: Mapping[str, Any], size: int, tasks: tuple[str, ...]) -> gym.Env:
    kwargs = {key: value for key, value in spec.items() if key != "id"}
    return CommonObservation(gym.make(spec["id"], **kwargs), size, tasks)


def make_multitask_vec(
    specs: Sequence[Mapping[str, Any]], vectorization: str = "async"
) -> gym.vector.VectorEnv:
    """A vector env over differently tasked envs, each ``{"id": ..., **make_kwargs}``.

    The common size is the largest state size among the specs (each env is built once here to
    read it); ``vectorization`` is ``"async"`` (one spawned process per env) or ``"sync"``.
    """
    if vectorization not in ("async", "sync"):
        raise ValueError(f"unknown vectorization {vectorization!r}; valid: async, sync")
    if not specs or any("id" not in spec for spec in specs):
        raise ValueError('make_multitask_vec needs a non-empty list of {"id": ..., ...} specs')
    sizes, names = [], []
    for spec in specs:
        env = gym.make(spec["id"], **{k: v for k, v in spec.items() if k != "id"})
        sizes.append(env.observation_space.shape[0])
        names.append(env.unwrapped.task.name)
        env.close()
    tasks = tuple(dict.fromkeys(names))
    size = max(sizes)
    functions = [lambda spec=spec: _make(spec, size, tasks) for spec in specs]
    if vectorization == "sync":
        return gym.vector.SyncVectorEnv(functions)
    # Spawned, not forked: the caller may hold threads (a renderer, a server) and forking a
    # multi-threaded process can deadlock the child (Python 3.12+ warns of it).
    return gym.vector.AsyncVectorEnv(functions, context="spawn")
