"""Headless Chromium driven over the DevTools protocol on a pipe (``--remote-debugging-pipe``: JSON
messages, each ended by a NUL byte, on the browser's file descriptors 3 and 4), so the tests need no
websocket library and no browser downloaded by a pip package: Debian's ``chromium`` (``make chromium``).

``python -m tests.report.chromium REPORT.html SCREENSHOT.png`` saves a screenshot of a page.
"""

from __future__ import annotations

import base64
import json
import os
import select
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
INSTALL = "run: sudo apt-get install chromium"


class Browser:
    """One headless Chromium; ``open`` loads a page into a tab of its own."""

    def __init__(self, width: int = 1280, height: int = 1600):
        if CHROMIUM is None:
            raise RuntimeError(f"chromium is not installed: {INSTALL}")
        self.profile = tempfile.mkdtemp(prefix="embodied-chromium-")
        to_browser, self._in = os.pipe()  # we write, the browser reads its fd 3
        self._out, from_browser = os.pipe()  # the browser writes its fd 4, we read

        def descriptors():
            os.dup2(to_browser, 3)
            os.dup2(from_browser, 4)

        command = [
            CHROMIUM,
            "--headless",
            "--remote-debugging-pipe",
            "--disable-gpu",
            "--no-first-run",
            "--hide-scrollbars",
            f"--window-size={width},{height}",
            f"--user-data-dir={self.profile}",
            *(["--no-sandbox"] if os.geteuid() == 0 else []),  # Chromium refuses its sandbox to root
            "about:blank",
        ]
        self.process = subprocess.Popen(
            command, pass_fds=(3, 4), preexec_fn=descriptors, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
        )
        os.close(to_browser)
        os.close(from_browser)
        self._buffer, self._next_id, self.events = b"", 0, []

    def _receive(self, deadline: float) -> dict[str, Any]:
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self._out], [], [], left)[0]:
                raise TimeoutError("chromium did not answer in time")
            chunk = os.read(self._out, 1 << 16)
            if not chunk:
                raise RuntimeError("chromium closed its DevTools pipe")
            self._buffer += chunk
        message, _, self._buffer = self._buffer.partition(b"\0")
        return json.loads(message)

    def call(self, method: str, params: dict | None = None, session: str | None = None, timeout: float = 30) -> dict:
        """The result of one DevTools command; the events that arrive meanwhile go to ``events``."""
        self._next_id += 1
        message = {"id": self._next_id, "method": method, "params": params or {}}
        if session is not None:
            message["sessionId"] = session
        os.write(self._in, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            reply = self._receive(deadline)
            if reply.get("id") == self._next_id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self.events.append(reply)

    def open(self, path: Path, timeout: float = 60) -> Page:
        target = self.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = self.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        page = Page(self, session)
        for domain in ("Page", "Runtime", "Log", "Network"):
            self.call(f"{domain}.enable", session=session)
        self.call("Page.navigate", {"url": Path(path).resolve().as_uri()}, session=session)
        page.evaluate(
            "new Promise(function (done) { if (document.readyState === 'complete') done(true);"
            " else window.addEventListener('load', function () { done(true); }); })",
            timeout=timeout,
        )
        return page

    def close(self) -> None:
        try:
            self.call("Browser.close", timeout=10)
        except (RuntimeError, TimeoutError, OSError):
            pass
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        os.close(self._in)
        os.close(self._out)
        shutil.rmtree(self.profile, ignore_errors=True)

    def __enter__(self) -> Browser:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class Page:
    def __init__(self, browser: Browser, session: str):
        self.browser, self.session = browser, session

    def evaluate(self, expression: str, timeout: float = 30) -> Any:
        """The value of a JavaScript expression (a promise is awaited); an exception in it fails here."""
        result = self.browser.call(
            "Runtime.evaluate",
            {"expression": expression, "awaitPromise": True, "returnByValue": True},
            session=self.session,
            timeout=timeout,
        )
        if "exceptionDetails" in result:
            raise RuntimeError(f"{expression[:80]}...: {result['exceptionDetails'].get('exception', result)}")
        return result["result"].get("value")

    def click(self, x: float, y: float) -> None:
        """A left click at viewport coordinates, as the mouse gives it."""
        for kind in ("mouseMoved", "mousePressed", "mouseReleased"):
            params = {"type": kind, "x": x, "y": y, "button": "left" if kind != "mouseMoved" else "none"}
            if kind != "mouseMoved":
                params["clickCount"] = 1
            self.browser.call("Input.dispatchMouseEvent", params, session=self.session)

    def screenshot(self, path: Path) -> Path:
        """A PNG of the whole page."""
        shot = self.browser.call(
            "Page.captureScreenshot", {"format": "png", "captureBeyondViewport": True}, session=self.session
        )
        Path(path).write_bytes(base64.b64decode(shot["data"]))
        return Path(path)

    def requests(self) -> list[str]:
        """The URL of every request this page made so far."""
        return [
            event["params"]["request"]["url"]
            for event in self.browser.events
            if event.get("sessionId") == self.session and event.get("method") == "Network.requestWillBeSent"
        ]

    def console_errors(self) -> list[str]:
        """Uncaught exceptions, ``console.error`` calls and error log entries of this page so far."""
        errors = []
        for event in self.browser.events:
            if event.get("sessionId") != self.session:
                continue
            method, params = event.get("method"), event.get("params", {})
            if method == "Runtime.exceptionThrown":
                details = params["exceptionDetails"]
                errors.append(str(details.get("exception", {}).get("description") or details.get("text")))
            elif method == "Runtime.consoleAPICalled" and params.get("type") == "error":
                errors.append(" ".join(str(arg.get("value", arg.get("description"))) for arg in params["args"]))
            elif method == "Log.entryAdded" and params["entry"].get("level") == "error":
                errors.append(f"{params['entry'].get('text')} ({params['entry'].get('url', '')})")
        return errors


def main(argv: list[str]) -> int:
    report, screenshot = argv
    with Browser() as browser:
        page = browser.open(Path(report))
        page.evaluate(PLOTS_DRAWN)
        page.screenshot(Path(screenshot))
        for error in page.console_errors():
            print(f"console error: {error}", file=sys.stderr)
    print(screenshot)
    return 0


# Resolves once every plotly figure of the page has been drawn (plotly sets _fullLayout when it has).
PLOTS_DRAWN = """new Promise(function (done) {
  (function check() {
    var plots = document.querySelectorAll(".plotly-graph-div");
    if (Array.prototype.every.call(plots, function (p) { return p._fullLayout; })) done(plots.length);
    else setTimeout(check, 50);
  })();
})"""


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
