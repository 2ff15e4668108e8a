"""Task configurations: scenes compile and rest stably, seeded layouts, metrics, waypoints."""

import dataclasses

import mujoco
import numpy as np
import pytest

from tooltransfer_env import geometry as geo
from tooltransfer_env import tasks, tools
from tooltransfer_env.envs import scene as scenes
from tooltransfer_env.tasks import HammerTask, HookLayout, HookTask, SweepLayout, SweepTask
from tooltransfer_env.tasks.base import CONSTRAINTS

TOOLS = tools.SOURCE_TOOLS + tools.REPLACEMENT_TOOLS
KEYFRAMES = {"sweep": range(7, 13), "hook": range(10, 12), "hammer": range(7, 8)}  # paper 5.1


def fresh(task, tool="paintbrush", seed=0):
    scene = scenes.scene(task, tool)
    data = mujoco.MjData(scene.model)
    layout = scene.task.sample_layout(np.random.default_rng(seed))
    scenes.reset_data(scene, data, layout)
    return scene, data, layout


@pytest.mark.parametrize("tool", TOOLS)
@pytest.mark.parametrize("task", tasks.names())
def test_scene_compiles_without_warnings_and_rests_stably_for_ten_seconds(task, tool, capfd):
    spec = scenes.build_spec(tasks.make(task), tools.get(tool))
    spec.compile()
    assert "warning" not in capfd.readouterr().err.lower()
    scene, data, layout = fresh(task, tool)
    objects = scene.objects.observation(data)
    tcp = data.site_xpos[scene.arm.tcp_site].copy()
    data.ctrl[scene.arm.actuators] = scene.arm.home_ctrl
    mujoco.mj_step(scene.model, data, round(10.0 / scene.model.opt.timestep))
    assert not data.warning.number.any(), data.warning.number
    assert np.all(np.isfinite(data.qpos))
    assert np.abs(scene.objects.observation(data) - objects).max() < 2e-3  # nothing moved
    assert np.linalg.norm(data.site_xpos[scene.arm.tcp_site] - tcp) < 2e-3
    assert scene.objects.metric(data, layout).performance == pytest.approx(0.0, abs=1e-3)


def test_scenes_are_compiled_once_per_task_and_tool():
    assert scenes.scene("hook", "mug") is scenes.scene("hook", "mug")
    assert scenes.scene("hook", "mug") is not scenes.scene("hook", "hammer")
    assert scenes.scene("hook", "mug") is not scenes.scene(HookTask(box_x=0.64), "mug")


@pytest.mark.parametrize("task", tasks.names())
def test_layouts_are_seeded_small_and_zero_range_is_the_fixed_reset(task):
    config = tasks.make(task)
    first = config.sample_layout(np.random.default_rng(7))
    assert first == config.sample_layout(np.random.default_rng(7))
    assert first != config.sample_layout(np.random.default_rng(8))
    fixed = config.fixed()
    assert fixed.sample_layout(np.random.default_rng(7)) == fixed.nominal_layout()
    assert fixed.sample_layout(np.random.default_rng(8)) == config.nominal_layout()


def test_layout_noise_stays_within_the_configured_ranges():
    rng = np.random.default_rng(0)
    hook, sweep, hammer = HookTask(), SweepTask(), HammerTask()
    for _ in range(200):
        box = hook.sample_layout(rng)
        assert abs(box.box_x - hook.box_x) <= hook.position_range
        assert abs(box.box_yaw) <= hook.yaw_range
        pile = sweep.sample_layout(rng).array() - sweep.nominal_layout().array()
        assert np.abs(pile).max() <= sweep.jitter and np.all(pile[:, 2] == 0)
        holder = hammer.sample_layout(rng)
        assert abs(holder.holder_y - hammer.holder_y) <= hammer.position_range


def test_unknown_task_lists_the_valid_ones():
    with pytest.raises(ValueError, match="valid tasks: hammer, hook, sweep"):
        tasks.make("pour")
    with pytest.raises(ValueError, match="even number"):
        SweepTask(pompoms=5)
    with pytest.raises(ValueError, match="could overlap"):
        SweepTask(jitter=0.005)
    with pytest.raises(ValueError, match="reach the table"):
        HammerTask(peg_length=0.2)


def test_hook_metric_is_the_edge_distance_to_the_target():
    scene, data, layout = fresh("hook", seed=3)
    task, objects = scene.task, scene.objects
    start = objects.metric(data, layout)
    hx = task.box_half_size[0]
    expected = layout.box_x - hx - task.target_x  # near edge to target, box nearly square
    assert start.score == pytest.approx(100 * expected, abs=0.6)
    assert start.performance == pytest.approx(0.0, abs=1e-12)
    assert start.extras["initial_distance_cm"] == pytest.approx(start.score)

    def score_with_box_at(x, yaw=0.0):
        objects.apply(data, HookLayout(x, task.target_y, yaw))
        return objects.metric(data, layout)

    assert score_with_box_at(task.target_x + 0.5 * hx).score == 0.0  # target under the box
    assert score_with_box_at(task.target_x + 0.5 * hx, yaw=0.5).performance == 1.0
    assert score_with_box_at(task.target_x + hx + 0.05).score == pytest.approx(5.0)
    assert score_with_box_at(layout.box_x + 0.1).performance == 0.0  # pushed away: clipped


def test_sweep_metric_counts_pompoms_off_the_top():
    scene, data, layout = fresh("sweep")
    assert scene.objects.metric(data, layout).score == 0
    positions = layout.array()
    positions[:3, 1] -= 0.3  # off the box's end
    positions[3, 2] = 0.01  # on the table under the top
    positions[4, 0] += 0.08  # off the box's side
    scene.objects.apply(data, SweepLayout(tuple(map(tuple, positions))))
    metric = scene.objects.metric(data, layout)
    assert metric.score == 5 and metric.performance == pytest.approx(0.5)


def test_peg_holds_against_light_loads_and_moves_under_a_firm_press():
    scene, data, layout = fresh("hammer")
    task, objects = scene.task, scene.objects
    peg = scene.model.body(task.prefixed("peg")).id

    def press(force, seconds=1.0):
        data.xfrc_applied[peg, 2] = -force
        mujoco.mj_step(scene.model, data, round(seconds / scene.model.opt.timestep))
        return objects.metric(data, layout)

    light = 0.6 * task.holding_force  # e.g. a 0.5 kg hammer resting on it weighs 5 N
    assert press(light).score < 0.5 and not press(light).extras["pressed"]
    firm = press(2.0 * task.holding_force)
    assert firm.extras["pressed"] == 1.0
    assert firm.performance == pytest.approx(1.0, abs=0.02)  # stopped at the joint's range
    assert firm.score == pytest.approx(1000 * task.max_depth, abs=1.0)


def test_hammer_performance_is_the_papers_binary_and_the_depth_stays_graded():
    """Paper Sec. 5.3: "whether the peg was pressed any lower"; depth stays in info and reward."""
    scene, data, layout = fresh("hammer")
    task, objects = scene.task, scene.objects
    slide = scene.model.joint(task.prefixed("peg_slide")).qposadr[0]
    threshold = tasks.hammer.PRESSED_THRESHOLD
    for depth, pressed in [(0.0, 0.0), (0.5 * threshold, 0.0), (0.005, 1.0), (task.max_depth, 1.0)]:
        data.qpos[slide] = -depth
        mujoco.mj_forward(scene.model, data)
        metric = objects.metric(data, layout)
        assert metric.performance == pressed == metric.extras["pressed"], depth
        assert metric.score == pytest.approx(1000.0 * depth)
        assert metric.extras["depth_fraction"] == pytest.approx(depth / task.max_depth)
        terms = objects.reward_terms(data, layout, objects.peg_top(data), metric)
        assert terms["performance"] == pytest.approx(
            task.reward.performance * depth / task.max_depth
        )
        pressed_far = depth / task.max_depth >= tasks.hammer.SUCCESS_THRESHOLD
        assert terms["success"] == task.reward.success * pressed_far


@pytest.mark.parametrize("task", tasks.names())
def test_reward_pays_progress_only_in_the_working_share(task):
    """v2: progress made by the hand or the tool's other surfaces earns no reward or success."""
    scene, data, layout = fresh(task)
    objects = scene.objects
    metric = objects.metric(data, layout)
    done = type(metric)(metric.score, 1.0, {**metric.extras, "depth_fraction": 1.0})
    tooltip = objects.focus(data, layout)
    full = objects.reward_terms(data, layout, tooltip, done, working_share=1.0)
    shared = objects.reward_terms(data, layout, tooltip, done, working_share=0.3)
    none = objects.reward_terms(data, layout, tooltip, done, working_share=0.0)
    weight = scene.task.reward.performance
    assert full["performance"] == pytest.approx(weight)
    assert shared["performance"] == pytest.approx(0.3 * weight)
    assert none["performance"] == 0.0
    assert full["success"] == scene.task.reward.success
    assert shared["success"] == none["success"] == 0.0
    assert full["reach"] == shared["reach"] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("task", tasks.names())
def test_waypoints_follow_the_layout_and_carry_valid_constraints(task):
    config = tasks.make(task)
    nominal = config.tooltip_waypoints(config.nominal_layout())
    assert len(nominal) + 1 in KEYFRAMES[task]  # + the start keyframe at home
    assert {w.constraint for w in nominal} <= set(CONSTRAINTS)
    assert nominal[0].constraint == "free" and nominal[-1].constraint == "free"
    assert any(w.constraint != "free" for w in nominal)
    moved = {
        "hook": HookTask(box_x=0.62, target_x=0.41),
        "sweep": SweepTask(box_x=0.46),
        "hammer": HammerTask(holder_x=0.51),
    }[task]
    shifted = moved.tooltip_waypoints(moved.nominal_layout())
    for a, b in zip(nominal, shifted, strict=True):
        assert b.pose[0] - a.pose[0] == pytest.approx(-0.04)
        np.testing.assert_allclose(a.pose[1:], b.pose[1:], atol=1e-12)


def test_waypoint_orientations_follow_the_tooltip_convention():
    # frames.py: hammer +z down at the peg; sweep +z along the sweep, +x down; hook +z towards
    # the robot (tilted down by a lean), +x down the tool.
    axis = lambda pose, i: geo.quat_to_matrix(pose[3:])[:, i]  # noqa: E731
    hammer = HammerTask().tooltip_waypoints(HammerTask().nominal_layout())[2].pose
    np.testing.assert_allclose(axis(hammer, 2), [0, 0, -1], atol=1e-12)
    sweep_task = SweepTask()
    sweep = sweep_task.tooltip_waypoints(sweep_task.nominal_layout())[2].pose
    heading = sweep_task.heading
    np.testing.assert_allclose(axis(sweep, 2), [np.sin(heading), -np.cos(heading), 0], atol=1e-12)
    np.testing.assert_allclose(axis(sweep, 0), [0, 0, -1], atol=1e-12)
    hook_task = dataclasses.replace(HookTask(), lean=0.0)
    hook = hook_task.tooltip_waypoints(hook_task.nominal_layout())[3].pose
    np.testing.assert_allclose(axis(hook, 2), [-1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(axis(hook, 0), [0, 0, -1], atol=1e-12)


def test_sweep_height_keeps_every_tool_clear_of_the_box_top():
    config = SweepTask()
    stroke = config.tooltip_waypoints(config.nominal_layout())[2].pose
    for name in TOOLS:
        tool = tools.get(name)
        model = scenes.scene(config, tool).model
        body = model.body(tools.tool_body_name(tool)).id
        tool_frame = geo.compose(stroke, geo.inverse(tool.tooltip("sweep")))  # world pose
        lowest = np.inf
        for geom in range(model.ngeom):
            if model.geom_bodyid[geom] != body or not model.geom_contype[geom]:
                continue
            mesh = model.geom_dataid[geom]
            start, count = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
            placed = geo.compose(
                tool_frame, geo.make_pose(model.geom_pos[geom], model.geom_quat[geom])
            )
            lowest = min(
                lowest,
                geo.transform_points(placed, model.mesh_vert[start : start + count])[:, 2].min(),
            )
        assert config.top + 0.002 < lowest < config.top + config.pompom_radius, (name, lowest)


def test_the_task_names_are_the_tasks_and_every_tool_has_a_tooltip_for_each():
    assert tasks.TASKS == tasks.names() == tuple(tasks.TASK_TYPES) == ("hook", "sweep", "hammer")
    assert tools.TASKS is tasks.TASKS
    assert all(tuple(tools.get(name).task_tooltips) == tasks.TASKS for name in tools.names())


@pytest.mark.parametrize("task", tasks.names())
def test_the_aim_term_prices_the_working_normals_angle_by_the_tooltips_lever(task):
    """Facing the task's direction costs nothing; facing away costs reach·aim·ℓ·π."""
    scene, data, layout = fresh(task)
    objects, weights = scene.objects, scene.task.reward
    metric = objects.metric(data, layout)
    tooltip = objects.focus(data, layout)
    direction = objects.working_direction(data, layout)
    assert np.linalg.norm(direction) == pytest.approx(1.0)
    waypoints = scene.task.tooltip_waypoints(layout)
    working = [w for w in waypoints if w.constraint != "free"]
    along = geo.rotate(working[0].pose[3:], [0.0, 0.0, 1.0])  # the task's own tooltip frame
    assert along @ direction == pytest.approx(1.0, abs=1e-6)

    def aim(normal, lever=0.15):
        return objects.reward_terms(data, layout, tooltip, metric, 1.0, normal, lever)["aim"]

    assert aim(direction) == pytest.approx(0.0, abs=1e-6)
    assert aim(-direction) == pytest.approx(-weights.reach * weights.aim * 0.15 * np.pi)
    assert aim(-direction, lever=0.3) == pytest.approx(2.0 * aim(-direction))
    assert objects.reward_terms(data, layout, tooltip, metric)["aim"] == 0.0  # no normal given
