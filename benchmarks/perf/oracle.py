"""Performance section of the correction oracle and the grid pipeline's stages.

Wall time, per task, to collect one correction matrix (the default teacher, replacement tool mug,
source tool hammer; target ≤ 2 s on one core), to demonstrate and plan a task with its DMP,
and to execute a plan in an ``ee_pose`` environment - the three costs of a grid cell; and
the time to execute each tool's own demonstration plan (median and max over tasks and tools,
target median ≤ 2 s; the figure tests/test_demos.py used to assert).
"""

from __future__ import annotations

import time

import numpy as np

from tooltransfer_env import tools
from tooltransfer_env.benchmarks.perf import SEED, Row
from tooltransfer_env.corrections.oracle import CorrectionOracle
from tooltransfer_env.envs.tool_transfer import ToolTransferEnv
from tooltransfer_env.skills.demos import demonstrate, execute_plan, task_model
from tooltransfer_env.tasks import TASKS

SOURCE, REPLACEMENT = "hammer", "mug"


def oracle_rows() -> list[Row]:
    """Per task: DMP demonstration + plan, one correction matrix, one plan execution (s)."""
    rows = []
    for task in TASKS:
        start = time.perf_counter()
        plan = task_model(demonstrate(task, SOURCE, SEED)).plan()
        planned = time.perf_counter()
        env = ToolTransferEnv(task=task, tool=REPLACEMENT, control_mode="ee_pose")
        oracle = CorrectionOracle(env, SOURCE)  # the default teacher
        oracle.collect(plan, seed=SEED)  # compiles and warms the scene
        warm = time.perf_counter()
        oracle.collect(plan, seed=SEED)
        collected = time.perf_counter()
        execute_plan(env, plan, seed=SEED)
        executed = time.perf_counter()
        rows += [
            Row("oracle", f"{task}: demonstrate + DMP plan", planned - start, "s"),
            Row("oracle", f"{task}: collect one correction matrix", collected - warm, "s"),
            Row("oracle", f"{task}: execute one plan", executed - collected, "s"),
        ]
    return rows


def own_plan_execution() -> list[Row]:
    """Seconds to execute each tool's own DMP plan (tasks × built-in tools, compiled env)."""
    seconds = []
    for task in TASKS:
        for tool in tools.BUILTIN_TOOLS:
            plan = task_model(demonstrate(task, tool, SEED)).plan()
            env = ToolTransferEnv(task=task, tool=tool, control_mode="ee_pose")
            env.reset(seed=SEED)  # compiles the scene outside the timing
            start = time.perf_counter()
            execute_plan(env, plan, seed=SEED)
            seconds.append(time.perf_counter() - start)
    return [
        Row("oracle", "own-tool plan execution median", float(np.median(seconds)), "s"),
        Row("oracle", "own-tool plan execution max", float(np.max(seconds)), "s"),
    ]
