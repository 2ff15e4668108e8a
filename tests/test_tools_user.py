"""User tools from mesh files: validation, CoACD, the cache, registration, use in the arm scene."""

from __future__ import annotations

import logging
from pathlib import Path

import mujoco
import pytest
import trimesh

from tooltransfer_env import cache, tools
from tooltransfer_env.robot.names import HOME_KEY
from tooltransfer_env.tools import registry, user
from tooltransfer_env.tools.frames import frame_pose, grasp_pose
from tooltransfer_env.tools.tool import check_inertia

HANDLE_RADIUS = 0.01


def _paddle() -> trimesh.Trimesh:
    """A 23 cm paddle: a 2 cm round handle along z and a 6 × 1 × 8 cm blade on its end."""
    handle = trimesh.creation.cylinder(
        radius=HANDLE_RADIUS, segment=[[0, 0, 0], [0, 0, 0.16]], sections=32
    )
    blade = trimesh.creation.box(
        [0.06, 0.01, 0.08], transform=trimesh.transformations.translation_matrix([0, 0, 0.19])
    )
    return trimesh.boolean.union([handle, blade], engine="manifold")


PADDLE_TOOLTIPS = {
    "face": frame_pose([0.0, 0.005, 0.22], [0, 1, 0], [0, 0, 1]),
    "back": frame_pose([0.0, -0.005, 0.22], [0, -1, 0], [0, 0, 1]),
    "butt": frame_pose([0.0, 0.0, 0.0], [0, 0, -1], [1, 0, 0]),
}
PADDLE_TASKS = {"hook": "face", "sweep": "back", "hammer": "butt"}
PADDLE_GRASP = grasp_pose([0.0, 0.0, 0.07], approach=[0, -1, 0], closing=[1, 0, 0])


@pytest.fixture(autouse=True)
def private_registry(monkeypatch) -> None:
    """Tools registered by a test are forgotten after it (other tests see the built-ins)."""
    tools.names()  # load the built-ins into the registry first
    monkeypatch.setattr(registry, "_tools", dict(registry._tools))


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch) -> Path:
    folder = tmp_path / "cache"
    monkeypatch.setenv(cache.CACHE_ENV, str(folder))
    return folder


def _from_mesh(path: Path, name: str, **overrides) -> tools.Tool:
    arguments = {
        "name": name,
        "grasp": PADDLE_GRASP,
        "tooltips": PADDLE_TOOLTIPS,
        "task_tooltips": PADDLE_TASKS,
        "mass": 0.12,
    }
    arguments.update(overrides)
    return tools.from_mesh(path, **arguments)


def test_a_mesh_made_on_the_fly_becomes_a_registered_tool_the_arm_can_hold(tmp_path, private_cache):
    path = tmp_path / "paddle.stl"
    _paddle().export(path)
    tool = _from_mesh(path, "test-paddle")
    assert tools.get("test-paddle") is tool and "test-paddle" in tools.names()
    assert tool.role == "user" and tool.mass == pytest.approx(0.12)
    check_inertia(tool.mass, tool.inertia, tool.name)
    assert tool.handle_width == pytest.approx(2 * HANDLE_RADIUS, abs=5e-4)  # measured at the TCP
    assert tool.visual_mesh.is_relative_to(private_cache)
    assert all(trimesh.load(p, force="mesh").is_convex for p in tool.collision_meshes)

    model = tools.arm_scene_with_tool(tool).compile()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(HOME_KEY).id)
    tools.close_fingers(model, data, tool)
    for _ in range(round(1.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    assert not any(data.warning[i].number for i in range(len(data.warning)))
    model.site(tools.tooltip_site_name(tool, "hook"))  # the tooltip site exists


def test_the_same_file_is_decomposed_once(tmp_path, monkeypatch):
    path = tmp_path / "paddle.obj"
    _paddle().export(path)
    first = _from_mesh(path, "test-cached-paddle", register=False)

    def no_coacd(mesh):
        raise AssertionError("CoACD ran again for a cached mesh")

    monkeypatch.setattr(user, "_decompose", no_coacd)
    second = _from_mesh(path, "test-cached-paddle", register=False, handle_width=0.02)
    assert second.collision_meshes == first.collision_meshes


def test_cache_dir_prefers_the_project_variable_then_xdg(monkeypatch, tmp_path):
    monkeypatch.setenv(cache.CACHE_ENV, str(tmp_path / "a"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "b"))
    assert cache.cache_dir() == tmp_path / "a"
    monkeypatch.delenv(cache.CACHE_ENV)
    assert cache.cache_dir() == tmp_path / "b" / "tooltransfer_env"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert cache.cache_dir() == Path.home() / ".cache" / "tooltransfer_env"


def _write_empty(path: Path) -> Path:
    path = path / "empty.obj"
    path.write_bytes(b"")
    return path


def _write_nan(path: Path) -> Path:
    path = path / "nan.obj"
    path.write_text(
        "v 0 0 0\nv nan 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n"
    )
    return path


def _write_huge(path: Path) -> Path:
    path = path / "huge.stl"
    trimesh.creation.box([10.0, 1.0, 1.0]).export(path)
    return path


def _write_text(path: Path) -> Path:
    path = path / "notes.txt"
    path.write_text("a shopping list, not a mesh\n")
    return path


def _write_garbage(path: Path) -> Path:
    path = path / "garbage.stl"
    path.write_bytes(bytes(range(256)) * 4)
    return path


def _write_open(path: Path) -> Path:
    path = path / "open.ply"
    box = trimesh.creation.box([0.1, 0.1, 0.1])
    trimesh.Trimesh(box.vertices, box.faces[:6]).export(path)  # half the box's faces
    return path


@pytest.mark.parametrize(
    ("write", "check"),
    [
        (_write_empty, "non-empty"),
        (_write_nan, "finite"),
        (_write_huge, "size"),
        (_write_text, "format"),
        (_write_garbage, "mesh"),
        (_write_open, "watertight"),
    ],
)
def test_broken_meshes_raise_errors_that_name_the_failed_check(tmp_path, write, check):
    path = write(tmp_path)
    with pytest.raises(ValueError, match=f"^{check} check failed: ") as error:
        _from_mesh(path, f"test-broken-{check}")
    assert path.name in str(error.value) or check == "format"
    assert f"test-broken-{check}" not in tools.names()


def test_huge_mesh_error_says_the_size_and_the_allowed_range(tmp_path):
    with pytest.raises(ValueError, match=r"is 10 m across; tools must be between 0.01 and 1.0 m"):
        _from_mesh(_write_huge(tmp_path), "test-huge")


def test_a_grasp_that_holds_nothing_is_refused(tmp_path):
    path = tmp_path / "paddle.stl"
    _paddle().export(path)
    far = grasp_pose([0.3, 0.0, 0.07], approach=[0, -1, 0], closing=[1, 0, 0])
    with pytest.raises(ValueError, match=r"^grasp check failed"):
        _from_mesh(path, "test-far-grasp", grasp=far)


def _write_fine_ball(tmp_path: Path) -> Path:
    """A 6 cm ball of 20,480 faces (a subdivided icosphere): a stand-in for a dense scan."""
    path = tmp_path / "ball.stl"
    trimesh.creation.icosphere(subdivisions=5, radius=0.03).export(path)
    return path


BALL_GRASP = grasp_pose([0.0, 0.0, 0.0], approach=[0, -1, 0], closing=[1, 0, 0])


def test_a_mesh_over_max_faces_is_simplified_and_says_so(tmp_path, caplog):
    path = _write_fine_ball(tmp_path)
    with caplog.at_level(logging.WARNING, logger=user.__name__):
        tool = _from_mesh(path, "test-fine-ball", grasp=BALL_GRASP, max_faces=2000)
    assert "ball.stl has 20480 faces, more than max_faces=2000" in caplog.text
    assert "max_faces=None" in caplog.text  # the option to keep every face
    visual = user.meshes.read_obj(tool.visual_mesh)
    assert len(visual.faces) <= 2000 and visual.is_watertight
    assert visual.volume == pytest.approx(trimesh.load(path).volume, rel=0.02)
    assert tool.handle_width == pytest.approx(0.06, abs=1e-3)


def test_max_faces_none_keeps_every_face_after_a_log_line_with_the_expected_wait(tmp_path, caplog):
    path = _write_fine_ball(tmp_path)
    with caplog.at_level(logging.WARNING, logger=user.__name__):
        tool = _from_mesh(path, "test-full-ball", grasp=BALL_GRASP, max_faces=None, register=False)
    assert len(user.meshes.read_obj(tool.visual_mesh).faces) == 20480
    assert "decomposing ball.stl (20480 faces) with CoACD: expect about 6 s" in caplog.text
    assert user.DEFAULT_MAX_FACES == 20_000  # the stated limit


def test_a_bad_max_faces_or_tool_name_is_refused_before_any_work(tmp_path, private_cache):
    path = _write_fine_ball(tmp_path)
    with pytest.raises(ValueError, match=r"max_faces must be an integer >= 4 or None; got 2\.5"):
        _from_mesh(path, "test-ball", grasp=BALL_GRASP, max_faces=2.5)
    with pytest.raises(ValueError, match="tool name 'my/ball' is not allowed"):
        _from_mesh(path, "my/ball", grasp=BALL_GRASP)
    assert not private_cache.exists()  # nothing was decomposed
