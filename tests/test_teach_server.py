"""The browser teacher's server: loopback only, malformed page messages, partial matrix, resume.

The page's messages are sent here as raw websocket frames, exactly as viser's page sends them
(msgpack maps), so malformed ones reach the real server; the oracle runs in a thread and waits
on the teacher like it does for a person.
"""

from __future__ import annotations

import ipaddress
import socket
import threading
import time

import numpy as np
import pytest
import viser
from listening import listening_addresses
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect

from tooltransfer_env.apps.browser import (
    CAMERA_MESSAGE,
    viser_message,
)
from tooltransfer_env.apps.teach import (
    BrowserTeacher,
    PageInputError,
    check_page_pose,
    exposure_warning,
    parse_pose_text,
)
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.corrections.oracle import CorrectionOracle
from tooltransfer_env.envs.tool_transfer import ToolTransferEnv
from tooltransfer_env.skills.demos import demonstrate, task_model

TASK, SOURCE, REPLACEMENT, SEED = "hammer", "hammer", "mug", 0
TIMEOUT = 120.0
DROPPED_BY_VISER = {
    "position of strings",
    "quaternion missing",
    "unknown element",
    "unknown property",
    "not msgpack",
    "unknown message type",
    "text frame",
}
"""Malformed messages viser itself drops (closing that page's connection) before the teacher."""


class Session:
    """A correction session run by the oracle in a thread, answered through the page."""

    def __init__(self, partial, seed=SEED):
        self.plan = task_model(demonstrate(TASK, SOURCE, seed)).plan()
        env = ToolTransferEnv(task=TASK, tool=REPLACEMENT, control_mode="ee_pose")
        self.teacher = BrowserTeacher(port=0, partial=partial)
        self.oracle = CorrectionOracle(env, SOURCE, self.teacher)
        self.result, self.error = None, None
        self.thread = threading.Thread(target=self._run, args=(seed,), daemon=True)
        self.thread.start()

    def _run(self, seed):
        try:
            self.result = self.oracle.collect(self.plan, seed=seed)
        except Exception as error:  # reported by the test
            self.error = error

    def wait_keyframe(self, index):
        deadline = time.monotonic() + TIMEOUT
        while time.monotonic() < deadline:
            assert self.error is None, self.error
            active = self.teacher.keyframe
            if active is not None and active.index == index:
                return active
            time.sleep(0.05)
        raise AssertionError(f"keyframe {index} was never shown")

    @property
    def uri(self):
        return f"ws://127.0.0.1:{self.teacher.server.get_port()}"

    def send(self, *frames) -> bool:
        """Send frames from a fresh page connection; whether the server closed it (a drop).

        The page introduces itself with its camera first (viser counts a page as connected
        from then on), as the real page does.  It then listens for 0.3 s, letting the server
        handle the frames before the page goes away.
        """
        with connect(self.uri, subprotocols=[f"viser-v{viser.__version__}"]) as page:
            try:
                for frame in (CAMERA_MESSAGE, *frames):
                    page.send(frame)
                deadline = time.monotonic() + 0.3
                while (left := deadline - time.monotonic()) > 0:
                    page.recv(timeout=left)  # the scene the server sends the page
            except TimeoutError:
                pass
            except ConnectionClosed:
                return True
        return False

    def press(self, control, value=True):
        """Use one of the page's controls as a person does (a nudge: ``moves`` and its name)."""
        updates = self.teacher.updates
        self.send(gui(self.teacher.controls[control], value))
        if control in ("moves", "turns"):
            assert wait_until(lambda: self.teacher.updates > updates), control

    def close(self):
        self.teacher.close()
        self.thread.join(timeout=30)


def wait_until(condition, timeout=TIMEOUT):
    """Whether ``condition()`` became true within ``timeout`` seconds."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.02)
    return True


def gizmo(position, wxyz):
    return viser_message(
        type="TransformControlsUpdateMessage",
        name="/gizmo",
        position=position,
        wxyz=wxyz,
        owner="",
    )


def gui(handle, value, prop="value"):
    return viser_message(type="GuiUpdateMessage", uuid=handle._impl.uuid, updates={prop: value})


@pytest.fixture
def session(tmp_path):
    running = Session(tmp_path / "m.partial.npz")
    yield running
    running.close()


@pytest.mark.slow
def test_the_page_listens_on_loopback_only(session):
    session.wait_keyframe(0)
    port = session.teacher.server.get_port()
    assert listening_addresses(port) == {"127.0.0.1"}
    local = set()
    for info in socket.getaddrinfo(socket.gethostname(), None, socket.AF_INET):
        address = info[4][0]
        if ipaddress.ip_address(address).is_loopback:
            continue
        with socket.socket() as probe:  # an address of a local interface can be bound
            try:
                probe.bind((address, 0))
            except OSError:
                continue
        local.add(address)
    for address in local:  # only this machine's own addresses, only our own port
        with socket.socket() as client, pytest.raises(ConnectionRefusedError):
            client.settimeout(5)
            client.connect((address, port))


def test_other_hosts_are_warned_about():
    assert exposure_warning("127.0.0.1") is None
    assert exposure_warning("localhost") is None
    assert exposure_warning("::1") is None
    for host in ("0.0.0.0", "192.168.1.7", "myhost.example"):
        assert "not on loopback" in exposure_warning(host)


@pytest.mark.parametrize(
    ("text", "error"),
    [
        ("", "type 7 numbers"),
        ("0.5 0 0.3 1 0 0", "got 6 items"),
        ("0.5 0 0.3 one 0 0 0", "type 7 numbers"),
        ("nan 0 0.3 1 0 0 0", "finite"),
        ("0.5 0 0.3 0 0 0 0", "unit norm"),
        ("3 0 0.3 1 0 0 0", "workspace"),
        ("1" * 300, "characters"),
    ],
)
def test_typed_poses_are_checked(text, error):
    with pytest.raises(PageInputError, match=error):
        parse_pose_text(text)


def test_a_typed_pose_is_normalized():
    pose = parse_pose_text("0.5, 0.0, 0.3, 0.0, 1.0, 0.0, 0.001")
    assert np.isclose(np.linalg.norm(pose[3:]), 1.0)
    np.testing.assert_array_equal(pose[:3], [0.5, 0.0, 0.3])
    with pytest.raises(PageInputError, match="numbers"):
        check_page_pose(["a", "b", "c"], (1, 0, 0, 0))


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore:.*does not match annotation:UserWarning")  # viser, on purpose
def test_malformed_page_messages_are_rejected_without_harm(session):
    teacher = session.teacher
    session.wait_keyframe(0)
    session.send(gui(teacher.controls["unchanged"], True))
    keyframe = session.wait_keyframe(1)
    partial = teacher.partial.read_bytes()
    target = teacher.target
    valid = keyframe.attempted + np.array([0.0, 0.01, 0.0, 0, 0, 0, 0])
    q = [float(v) for v in valid[3:]]
    p = [float(v) for v in valid[:3]]
    malformed = {
        "NaN position": gizmo([float("nan"), 0.0, 0.3], q),
        "infinite quaternion": gizmo(p, [float("inf"), 0.0, 0.0, 0.0]),
        "position out of the workspace": gizmo([5.0, 0.0, 0.3], q),
        "zero quaternion": gizmo(p, [0.0, 0.0, 0.0, 0.0]),
        "quaternion of norm 3": gizmo(p, [3.0, 0.0, 0.0, 0.0]),
        "position of 2 numbers": gizmo(p[:2], q),
        "position of strings": gizmo(["a", "b", "c"], q),
        "quaternion missing": gizmo(p, None),
        "unknown nudge": gui(teacher.controls["moves"], "DROP TABLE"),
        "nudge of a list": gui(teacher.controls["moves"], [1, 2]),
        "typed words": gui(teacher.controls["typed"], "hello"),
        "typed 6 numbers": gui(teacher.controls["typed"], "0.5 0 0.3 1 0 0"),
        "typed NaN": gui(teacher.controls["typed"], "nan 0 0.3 1 0 0 0"),
        "typed overflow": gui(teacher.controls["typed"], "1e400 0 0.3 1 0 0 0"),
        "typed 10 000 characters": gui(teacher.controls["typed"], "0" * 10_000),
        "unknown element": viser_message(
            type="GuiUpdateMessage", uuid="nope", updates={"value": 1}
        ),
        "unknown property": gui(teacher.controls["confirm"], True, prop="no_such_property"),
        "not msgpack": b"\xc1\xff garbage",
        "unknown message type": viser_message(type="FormatDiskMessage", disk="/"),
        "text frame": "TransformControlsUpdateMessage",
    }
    assert len(malformed) == 20
    # Each frame is followed by a press of "Back to attempted pose" (the pose shown already):
    # viser reads a page's frames in order, so once that press is handled, the frame before it
    # was dropped or handed to the teacher, whose handlers run in a pool.
    probe = gui(teacher.controls["reset"], True)
    outcome = {}
    for kind, frame in malformed.items():
        before, updates = teacher.rejections, teacher.updates
        if not session.send(frame, probe):  # a closed connection: viser dropped the frame
            assert wait_until(lambda u=updates: teacher.updates > u), kind
            if kind not in DROPPED_BY_VISER:
                assert wait_until(lambda b=before: teacher.rejections > b), kind
        assert session.error is None and session.thread.is_alive(), kind
        assert teacher.keyframe is not None and teacher.keyframe.index == 1, kind
        np.testing.assert_array_equal(teacher.target, target, err_msg=kind)
        assert teacher.partial.read_bytes() == partial, kind
        outcome[kind] = "rejected" if teacher.rejections == before + 1 else "dropped by viser"
    assert outcome == {
        kind: "dropped by viser" if kind in DROPPED_BY_VISER else "rejected" for kind in malformed
    }

    far = [0.85, 0.45, 0.7]  # in the workspace box, out of the arm's reach
    updates = teacher.updates
    session.send(gizmo(far, [0.0, 0.0, 1.0, 0.0]))
    assert wait_until(lambda: teacher.updates > updates)
    before = teacher.rejections
    session.send(gui(teacher.controls["confirm"], True))
    assert wait_until(lambda: teacher.rejections > before)
    assert not teacher.target_reachable and teacher.keyframe.index == 1
    assert "unreachable" in teacher.status
    assert teacher.partial.read_bytes() == partial

    updates = teacher.updates
    session.send(gizmo(p, q))
    assert wait_until(lambda: teacher.updates > updates)
    session.send(gui(teacher.controls["confirm"], True))
    session.wait_keyframe(2)
    saved = CorrectionMatrix.load(teacher.partial)
    assert len(saved) == 2 and saved.teacher["partial"] and saved.teacher["kind"] == "person"
    np.testing.assert_allclose(saved.corrected[1], valid, rtol=0, atol=1e-12)
    assert saved.corrected_mask.tolist() == [False, True]


@pytest.mark.slow
def test_a_restarted_session_resumes_from_the_partial_matrix(tmp_path):
    partial = tmp_path / "m.partial.npz"
    first = Session(partial)
    first.wait_keyframe(0)
    first.press("moves", "+Z")
    first.press("confirm")
    first.wait_keyframe(1)
    first.press("undo")  # back to keyframe 0: the file holds no answer
    first.wait_keyframe(0)
    assert not partial.exists()
    first.press("moves", "-Z")
    first.press("confirm")
    first.wait_keyframe(1)
    first.press("unchanged")
    first.wait_keyframe(2)
    saved = CorrectionMatrix.load(partial)
    first.close()  # the tab and the server are gone; the answers are not
    assert first.error is not None and "closed" in str(first.error)

    with pytest.raises(ValueError, match="another session"):
        other = BrowserTeacher(port=0, partial=partial)
        other.begin(_session_for(seed=1))
    second = Session(partial)
    try:
        second.wait_keyframe(2)  # keyframes 0 and 1 come from the file
        for index in range(2, len(second.plan.keyframe_times)):
            second.wait_keyframe(index)
            second.press("unchanged")
        second.thread.join(timeout=TIMEOUT)
        matrix = second.result
        np.testing.assert_array_equal(matrix.corrected[:2], saved.corrected)
        assert matrix.corrected_mask.tolist()[:2] == [True, False]
        info = matrix.teacher["keyframe_info"]
        assert [i.get("resumed", False) for i in info[:3]] == [True, True, False]
        assert matrix.teacher["kind"] == "person"
    finally:
        second.close()


def _session_for(seed):
    from tooltransfer_env.corrections.teachers import TeachingSession

    plan = task_model(demonstrate(TASK, SOURCE, seed)).plan()
    env = ToolTransferEnv(task=TASK, tool=REPLACEMENT, control_mode="ee_pose")
    return TeachingSession(env, SOURCE, plan, seed, np.random.default_rng(seed))
