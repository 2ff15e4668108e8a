"""The teaching page in a real browser: ``tooltransfer-teach`` as a process, headless chromium.

Shared by the real-browser test and the latency benchmark (:mod:`perf_teach`), so both drive
the same app the same way.  The browser is Debian's ``chromium`` (``apt-get install -y
chromium``) driven by Playwright; Playwright never downloads a browser of its own here.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import msgspec
import numpy as np

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)
INSTALL_HINT = "install Debian's chromium: apt-get update && apt-get install -y chromium"
START_TIMEOUT = 180.0
"""Seconds the app may take to plan the task and start serving (2 loaded cores)."""
PAGE_TIMEOUT = 180_000
"""Milliseconds a page element may take to appear."""
VIEWPORT = {"width": 800, "height": 500}
"""Page size (software WebGL redraws every pixel: smaller is lighter on the CPU)."""


def viser_message(**fields: object) -> bytes:
    """A raw websocket frame as viser's page sends it (msgpack of the message's fields)."""
    return msgspec.msgpack.encode(fields)


CAMERA_MESSAGE = viser_message(
    type="ViewerCameraMessage",
    wxyz=[1.0, 0.0, 0.0, 0.0],
    position=[1.2, -0.8, 0.8],
    fov=1.0,
    near=0.01,
    far=100.0,
    image_height=480,
    image_width=640,
    look_at=[0.5, 0.0, 0.2],
    up_direction=[0.0, 0.0, 1.0],
)
"""The camera report a page sends on connecting; the server draws nothing before it."""
_URL = re.compile(r"Correct the keyframes at (http://\S+)")
_POSE = re.compile(r"pose #(\d+): \[([^\]]*)\]")


@dataclass
class TeachApp:
    """A running ``tooltransfer-teach``: its process, page address and output file."""

    process: subprocess.Popen
    url: str
    log: Path

    @property
    def port(self) -> int:
        """The port the page is served on."""
        return int(self.url.rsplit(":", 1)[1])

    def output(self) -> str:
        """What the app printed so far."""
        return self.log.read_text(errors="replace")


@contextmanager
def teach_app(out: Path, *arguments: str) -> Iterator[TeachApp]:
    """Start ``tooltransfer-teach --port 0 --out out *arguments``; stop it on exit."""
    log = out.with_suffix(".log")
    command = [
        sys.executable,
        "-m",
        "tooltransfer_env.apps.teach",
        "--port",
        "0",
        "--out",
        str(out),
    ]
    environment = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    with log.open("w") as stream:
        process = subprocess.Popen(
            [*command, *arguments], stdout=stream, stderr=subprocess.STDOUT, env=environment
        )
    try:
        deadline = time.monotonic() + START_TIMEOUT
        while not (match := _URL.search(log.read_text(errors="replace"))):
            if process.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"tooltransfer-teach did not start:\n{log.read_text()}")
            time.sleep(0.2)
        yield TeachApp(process, match.group(1), log)
    finally:
        if process.poll() is None:
            process.terminate()
            process.wait(timeout=30)


@contextmanager
def chromium_page(url: str) -> Iterator[object]:
    """A Playwright page of headless Debian chromium showing ``url`` (a fresh profile)."""
    if not CHROMIUM.exists():
        raise RuntimeError(f"{CHROMIUM} is missing: {INSTALL_HINT}")
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory(prefix="teach-chromium-") as profile:
        with sync_playwright() as playwright:
            context = playwright.chromium.launch_persistent_context(
                profile,
                executable_path=str(CHROMIUM),
                args=list(CHROMIUM_ARGS),
                headless=True,
                viewport=VIEWPORT,
            )
            try:
                page = context.pages[0] if context.pages else context.new_page()
                page.set_default_timeout(PAGE_TIMEOUT)
                page.goto(url)
                yield page
            finally:
                context.close()


class TeachPage:
    """What a person does on the teaching page, as Playwright calls."""

    def __init__(self, page: object) -> None:
        self.page = page

    def wait_keyframe(self, index: int, total: int) -> None:
        """Wait until keyframe ``index`` (0-based) of ``total`` is shown."""
        self.page.get_by_text(f"Keyframe {index + 1} / {total}").wait_for()
        self.page.get_by_text("then Confirm").wait_for()

    def readout(self) -> tuple[int, np.ndarray]:
        """The page's pose counter and the pose it shows (the one Confirm sends)."""
        match = _POSE.search(self.page.text_content("body") or "")
        if match is None:
            raise AssertionError("the page shows no pose readout")
        return int(match.group(1)), np.array(json.loads(f"[{match.group(2)}]"))

    def _after(self, action, count: int) -> np.ndarray:
        action()
        self.page.wait_for_function(
            "n => { const m = document.body.textContent.match(/pose #(\\d+)/);"
            " return m && Number(m[1]) > n; }",
            arg=count,
        )
        return self.readout()[1]

    def nudge(self, button: str) -> np.ndarray:
        """Press a nudge button (``+X``, ``-Rz``, ...); return the pose shown after it."""
        count, _ = self.readout()
        return self._after(lambda: self.press(button), count)

    def type_pose(self, pose: np.ndarray) -> np.ndarray:
        """Type ``pose`` into the pose field; return the pose shown after it."""
        count, _ = self.readout()
        field = self.page.get_by_role("textbox").first
        text = " ".join(repr(float(v)) for v in pose)
        return self._after(lambda: (field.fill(text), field.press("Enter")), count)

    def press(self, name: str) -> None:
        """Click the button ``name`` with a DOM click event.

        (No wait for the software-rendered page to settle, which can take seconds on a
        busy CPU.)
        """
        self.button(name).dispatch_event("click")

    def button(self, name: str) -> object:
        """The page's button labelled exactly ``name``."""
        return self.page.get_by_role("button", name=name, exact=True)

    def message(self) -> str:
        """The page's whole text (status and messages)."""
        return self.page.text_content("body") or ""
