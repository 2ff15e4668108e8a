"""Check generated tool families: ``python -m tooltransfer_env.benchmarks.studies.family_check``.

For each member of each family (default: every family, 20 members, seed 0):

* **tool checks** (:func:`~tooltransfer_env.tools.asset_check.check_tool`): the visual mesh is a
  watertight solid equal to the design's, every collision piece is closed and convex and their
  union has the mesh's volume, mass and inertia are the design's and positive, every tooltip
  sits on the surface facing out, and the handle fits the 85 mm gripper opening;
* **scenes**: each task's scene with the tool compiles, and 10 s of the arm holding still at
  home (the tool in hand, the objects placed) raise no MuJoCo warning and end at rest;
* **own demonstration**: for every task the family is meant for, the tool's own DMP plan
  (seed 0) scores at least 0.9.

It prints a table of pass counts per family, with the generation time per tool uncached
(design, CoACD, files) and cached (design and content hash, then reading the folder).  The
cache is a fresh temporary folder unless ``--cache`` names one.  Each member's outcome is
appended to ``--out`` (JSON lines) as it is made; a rerun skips the members recorded there.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

import mujoco
import numpy as np
from tqdm import tqdm

from tooltransfer_env.cache import cache_at
from tooltransfer_env.envs.tool_transfer import ToolTransferEnv
from tooltransfer_env.skills.demos import demonstrate, execute_plan, task_model
from tooltransfer_env.tasks import TASKS
from tooltransfer_env.tools import families, registry
from tooltransfer_env.tools.asset_check import check_tool
from tooltransfer_env.tools.metadata import load_tool
from tooltransfer_env.tools.tool import MAX_HANDLE_WIDTH

HOLD_SECONDS = 10.0
AT_REST = 0.02
"""Largest joint speed (m/s or rad/s) left after the hold for the scene to count as at rest."""
DEMO_THRESHOLD = 0.9


@dataclasses.dataclass(frozen=True)
class MemberCheck:
    """One member's outcome."""

    name: str
    family: str
    tool_ok: bool
    tool_problems: tuple[str, ...]
    scenes_ok: bool
    scene_problems: tuple[str, ...]
    demo_performance: dict[str, float]
    uncached_s: float
    cached_s: float

    @property
    def demos_ok(self) -> bool:
        """Every task the family is meant for scored at least :data:`DEMO_THRESHOLD`."""
        return all(value >= DEMO_THRESHOLD for value in self.demo_performance.values())

    @property
    def passed(self) -> bool:
        """All three checks passed."""
        return self.tool_ok and self.scenes_ok and self.demos_ok


def _warnings(data: mujoco.MjData) -> list[str]:
    return [
        f"{mujoco.mjtWarning(i).name} x{data.warning[i].number}"
        for i in range(len(data.warning))
        if data.warning[i].number
    ]


def hold_still(task: str, tool: str) -> list[str]:
    """Problems of ``task``'s scene with ``tool`` over :data:`HOLD_SECONDS` held at home."""
    env = ToolTransferEnv(task, tool, control_mode="ee_pose")
    env.reset(seed=0)
    home = env.tcp_pose()
    problems = [f"{task}: {w} after reset" for w in _warnings(env.data)]
    for _ in range(round(HOLD_SECONDS / env.dt)):
        env.step(home)
    problems += [f"{task}: {w} while holding" for w in _warnings(env.data)]
    speed = float(np.abs(env.data.qvel).max())
    if not np.all(np.isfinite(env.data.qpos)) or speed > AT_REST:
        problems.append(f"{task}: not at rest after {HOLD_SECONDS:g} s (max speed {speed:.3g})")
    env.close()
    return problems


def own_demonstration(task: str, tool: str, seed: int = 0) -> float:
    """Performance of ``tool``'s own demonstration of ``task``, planned by its DMP."""
    env = ToolTransferEnv(task, tool, control_mode="ee_pose")
    plan = task_model(demonstrate(task, tool, seed)).plan()
    performance = execute_plan(env, plan, seed=seed).performance
    env.close()
    return performance


def check_member(member: families.Member) -> MemberCheck:
    """Generate ``member`` (timing it uncached, then cached) and run every check on it."""
    start = time.perf_counter()
    design = families.member_design(member)
    try:
        folder = families.tool_folder(design)
    except ValueError as error:  # CoACD found no pieces that match the volume
        return MemberCheck(member.name, member.family, False, (str(error),), False, (), {}, 0, 0)
    uncached = time.perf_counter() - start
    start = time.perf_counter()
    folder = families.tool_folder(families.member_design(member))
    tool = load_tool(folder)
    cached = time.perf_counter() - start
    registry.register_member(tool)
    result = check_tool(families.as_generated(design, folder), folder)
    tool_problems = list(result.violations)
    if not 0.0 < tool.handle_width <= MAX_HANDLE_WIDTH or tool.mass <= 0:
        tool_problems.append(f"mass {tool.mass} kg, handle width {tool.handle_width} m")
    scene_problems = [problem for task in TASKS for problem in hold_still(task, tool.name)]
    family = families.FAMILIES[member.family]
    demos = {task: own_demonstration(task, tool.name) for task in family.tasks}
    return MemberCheck(
        name=member.name,
        family=member.family,
        tool_ok=not tool_problems,
        tool_problems=tuple(tool_problems),
        scenes_ok=not scene_problems,
        scene_problems=tuple(scene_problems),
        demo_performance=demos,
        uncached_s=uncached,
        cached_s=cached,
    )


def table(checks: Sequence[MemberCheck]) -> str:
    """Markdown table: pass counts and generation times per family."""
    lines = [
        "| family | tools | tool checks | scenes 10 s | own demo ≥ 0.9 | all | "
        "uncached s/tool | cached s/tool |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for family in dict.fromkeys(c.family for c in checks):
        chosen = [c for c in checks if c.family == family]
        n = len(chosen)
        counts = [sum(getattr(c, key) for c in chosen) for key in ("tool_ok", "scenes_ok")]
        counts += [sum(c.demos_ok for c in chosen), sum(c.passed for c in chosen)]
        uncached = np.mean([c.uncached_s for c in chosen])
        cached = np.mean([c.cached_s for c in chosen])
        lines.append(
            f"| {family} | {n} | "
            + " | ".join(f"{count}/{n}" for count in counts)
            + f" | {uncached:.1f} | {cached:.2f} |"
        )
    return "\n".join(lines)


def _lines(path: Path) -> list[str]:
    return [line for line in path.read_text().splitlines() if line] if path.exists() else []


def main(argv: Sequence[str] | None = None) -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--families", nargs="*", default=list(families.FAMILIES))
    parser.add_argument("--size", type=int, default=20, help="members per family (default 20)")
    parser.add_argument(
        "--first",
        type=int,
        default=0,
        help="first member index (a second process can start higher)",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--cache", type=Path, default=None, help="cache folder (default: fresh)")
    parser.add_argument("--out", type=Path, default=Path("results/family_check.jsonl"))
    parser.add_argument(
        "--table", action="store_true", help="print the table of the members in --out; no checks"
    )
    args = parser.parse_args(argv)
    cache = args.cache or Path(tempfile.mkdtemp(prefix="tooltransfer-family-check-"))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    # Index by index across the families, so a run cut short leaves every family sampled.
    members = [
        families.Member(family, args.seed, index)
        for index in range(args.first, args.size)
        for family in args.families
    ]
    checks = [MemberCheck(**json.loads(line)) for line in _lines(args.out)]
    done = {check.name for check in checks}
    if args.table:
        members = [m for m in members if m.name in done]
    with cache_at(cache), open(args.out, "a") as out:
        for member in tqdm(
            [m for m in members if m.name not in done], unit="tool", file=sys.stderr
        ):
            check = check_member(member)
            checks.append(check)
            out.write(json.dumps(dataclasses.asdict(check)) + "\n")
            out.flush()
            if not check.passed:
                print(f"{member.name}: {check}", file=sys.stderr)
    wanted = {m.name: None for m in members}
    for check in checks:  # the first record of each member (two processes may overlap)
        if check.name in wanted and wanted[check.name] is None:
            wanted[check.name] = check
    print(table([check for check in wanted.values() if check is not None]))


if __name__ == "__main__":
    main()
