"""The browser teacher in a real browser: tooltransfer-teach served, headless chromium driving it.

A person's session on the default task (hammer, 7 keyframes): nudges, a typed pose, an
unreachable pose refused, a keyframe confirmed unchanged, an undo; the saved matrix must hold
exactly the poses the page showed when Confirm was pressed.
"""

from __future__ import annotations

import numpy as np
import pytest
from listening import listening_addresses

from tooltransfer_env.apps.browser import (
    CHROMIUM,
    TeachPage,
    chromium_page,
    teach_app,
)
from tooltransfer_env.corrections import CorrectionMatrix

KEYFRAMES = 7  # the hammer task's plan

pytestmark = pytest.mark.needs_chromium


def test_chromium_is_the_debian_browser_playwright_drives():
    assert CHROMIUM.is_file()
    assert CHROMIUM.stat().st_mode & 0o111, f"{CHROMIUM} is not executable"


@pytest.mark.slow
def test_a_person_corrects_every_keyframe_in_the_browser(tmp_path):
    out = tmp_path / "person.npz"
    expected: list[np.ndarray] = []
    with teach_app(out) as app, chromium_page(app.url) as page:
        assert listening_addresses(app.port) == {"127.0.0.1"}, "must listen on loopback only"
        person = TeachPage(page)

        person.wait_keyframe(0, KEYFRAMES)
        _, attempted = person.readout()
        far = np.array([0.85, 0.45, 0.7, 0.0, 0.0, 1.0, 0.0])  # in the workspace box, out of reach
        person.type_pose(far)
        assert "unreachable" in person.message()
        person.press("Confirm")
        page.get_by_text("this pose is unreachable").wait_for()
        np.testing.assert_allclose(person.nudge("Back to attempted pose"), attempted)
        person.nudge("+X")
        person.nudge("+X")
        expected.append(person.nudge("-Rz"))
        assert not np.allclose(expected[0], attempted)
        person.press("Confirm")

        person.wait_keyframe(1, KEYFRAMES)
        _, attempted = person.readout()
        typed = attempted + np.array([0.0, 0.0, 0.012, 0, 0, 0, 0])
        expected.append(person.type_pose(typed))
        np.testing.assert_allclose(expected[1], typed, atol=1e-12)
        person.press("Confirm")

        person.wait_keyframe(2, KEYFRAMES)
        expected.append(person.readout()[1])  # the attempted pose
        person.press("Confirm unchanged")

        person.wait_keyframe(3, KEYFRAMES)
        person.nudge("+Z")
        person.press("Confirm")
        person.wait_keyframe(4, KEYFRAMES)
        person.press("Undo last confirmation")  # takes back keyframe 3
        person.wait_keyframe(3, KEYFRAMES)
        expected.append(person.nudge("-Y"))
        person.press("Confirm")

        for index, button in zip(range(4, KEYFRAMES), ("-X", "+Y", "+Z"), strict=True):
            person.wait_keyframe(index, KEYFRAMES)
            expected.append(person.nudge(button))
            person.press("Confirm")
        assert app.process.wait(timeout=60) == 0, app.output()
    assert f"Saved {out}" in app.output()

    matrix = CorrectionMatrix.load(out)
    assert len(matrix) == KEYFRAMES
    np.testing.assert_allclose(matrix.corrected, np.array(expected), rtol=0, atol=1e-12)
    assert matrix.corrected_mask.tolist() == [True, True, False, True, True, True, True]
    assert matrix.reachable.all()
    assert matrix.teacher["kind"] == "person"
    seconds = [info["seconds"] for info in matrix.teacher["keyframe_info"]]
    assert len(seconds) == KEYFRAMES and all(s > 0 for s in seconds)
    assert not (tmp_path / "person.partial.npz").exists()
