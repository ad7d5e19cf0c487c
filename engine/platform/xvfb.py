"""A private virtual X server (Xvfb) for a window where there is no screen.

The window tests and ``bench/window_fps.py`` run real windows on machines
without a display: each starts its own server, which picks a free display
number and reports it (``-displayfd``), so runs side by side never collide.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import time

from engine.errors import DisplayUnavailableError

START_S = 20.0  # how long the server may take to report its display


def start_xvfb(screen: str = "800x600x24") -> tuple[subprocess.Popen, str]:
    """Start Xvfb with one screen of ``screen`` (WxHxDEPTH); the server and its
    DISPLAY name (``":N"``). Stop it with ``terminate()``. Raises
    DisplayUnavailableError when Xvfb is not installed or does not start."""
    if shutil.which("Xvfb") is None:
        raise DisplayUnavailableError("Xvfb is not installed (apt-get install xvfb)")
    read, write = os.pipe()
    server = subprocess.Popen(
        ["Xvfb", "-displayfd", str(write), "-screen", "0", screen, "-nolisten", "tcp"],
        pass_fds=(write,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    os.close(write)
    number = b""
    deadline = time.monotonic() + START_S
    while not number.endswith(b"\n") and time.monotonic() < deadline:
        chunk = os.read(read, 16)
        if not chunk:
            break
        number += chunk
    os.close(read)
    if not number.strip():
        server.kill()
        raise DisplayUnavailableError("Xvfb did not start")
    return server, f":{number.decode().strip()}"
