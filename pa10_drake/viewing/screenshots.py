"""Pictures of Meshcat pages in headless Chromium (Debian's `chromium`, software WebGL through
SwiftShader): the replay at a chosen time, the live page with its controls open. Used by the
tests and by scripts/meshcat_screenshots.py (docs/images/).

The flags are the ones known to give WebGL here. Pages are shot once a JavaScript condition
holds (`Screenshot(..., ready=...)`); `PausedAt` shows the replay's frame at a chosen time.
"""

from __future__ import annotations

import asyncio
import base64
import json
import shutil
import subprocess
import tempfile
import time
import urllib.request
from pathlib import Path

import numpy as np

WIDTH, HEIGHT = 1024, 768
FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
    "--use-angle=swiftshader", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
)


def Chromium() -> str | None:
    """The chromium executable, or None when it is not installed."""
    return shutil.which("chromium") or (
        "/usr/bin/chromium" if Path("/usr/bin/chromium").exists() else None)


def PausedAt(html: str, t: float) -> str:
    """The replay's HTML with a script that, once the recording is loaded (it then plays from
    its start), pauses it and moves every clip to t [s] (Meshcat's `seek`, as its time
    scrubber does); `window.pa10_seeked` is set two frames later, when the frame at t is
    drawn. Independent of how fast the page renders."""
    script = (
        "<script>\nconst pa10_seek = setInterval(() => {\n"
        "  const a = viewer.animator;\n"
        "  if (a.actions.length === 0) return;\n"
        "  clearInterval(pa10_seek);\n"
        f"  a.pause(); a.seek({t:.6f}); a.display_progress({t:.6f});\n"
        "  requestAnimationFrame(() => requestAnimationFrame(() => "
        "{ window.pa10_seeked = true; }));\n"
        "}, 5);\n</script>\n</body>")
    return html.replace("</body>", script, 1)


def WithControlsOpen(html: str) -> str:
    """The page with Meshcat's control panel open (it opens closed)."""
    script = ("<script>\nsetTimeout(() => { viewer.gui.open(); "
              "for (const f of Object.values(viewer.gui.__folders)) f.open(); }, 500);\n"
              "</script>\n</body>")
    return html.replace("</body>", script, 1)


def Screenshot(page: str, png: Path, *, ready: str = "true", settle_s: float = 0.5,
               timeout_s: float = 120.0) -> np.ndarray:
    """Renders `page` (a file path or URL) at 1024 × 768 into `png` once the JavaScript
    expression `ready` is true (then `settle_s` more); returns its RGB in [0, 1]
    (768 × 1024 × 3). Raises RuntimeError if Chromium is missing or the page never gets
    ready.

    Chromium runs headless and is driven over its DevTools protocol (a websocket, through
    tornado, which dask's distributed brings): `--screenshot` with `--virtual-time-budget`
    hung now and then on a loaded machine, and `--timeout` shoots before anything is drawn.
    """
    from matplotlib.image import imread

    chromium = Chromium()
    if chromium is None:
        raise RuntimeError("chromium is not installed (apt-get install -y chromium)")
    url = page if "://" in str(page) else f"file://{Path(page).resolve()}"
    png = Path(png)
    png.unlink(missing_ok=True)
    # ignore_cleanup_errors: chromium may still write into its profile while exiting
    with tempfile.TemporaryDirectory(ignore_cleanup_errors=True) as profile:
        cmd = [chromium, *FLAGS, f"--user-data-dir={profile}",
               f"--window-size={WIDTH},{HEIGHT}", "--remote-debugging-port=0",
               "about:blank"]
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            port = _DevToolsPort(Path(profile), proc, timeout_s)
            data = asyncio.run(asyncio.wait_for(
                _Capture(port, url, ready, settle_s), timeout=timeout_s))
        except (OSError, asyncio.TimeoutError, RuntimeError) as e:
            raise RuntimeError(f"chromium gave no screenshot of {page}: "
                               f"{type(e).__name__}: {e}") from None
        finally:
            proc.terminate()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
    png.write_bytes(base64.b64decode(data))
    image = imread(str(png))[..., :3]
    if image.shape != (HEIGHT, WIDTH, 3):
        raise RuntimeError(f"{png}: {image.shape}, expected {(HEIGHT, WIDTH, 3)}")
    return image


def _DevToolsPort(profile: Path, proc, timeout_s: float) -> int:
    """The port Chromium chose (`--remote-debugging-port=0` writes it into the profile)."""
    deadline = time.monotonic() + timeout_s
    marker = profile / "DevToolsActivePort"
    while time.monotonic() < deadline:
        if marker.exists():
            text = marker.read_text().split()
            if text:
                return int(text[0])
        if proc.poll() is not None:
            raise RuntimeError(f"chromium exited ({proc.returncode}) before it listened")
        time.sleep(0.05)
    raise RuntimeError("chromium opened no DevTools port")


async def _Capture(port: int, url: str, ready: str, settle_s: float) -> str:
    """Navigates the first page to `url`, waits until `ready` evaluates true, and returns a
    PNG screenshot (base64)."""
    from tornado.websocket import websocket_connect

    with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10) as r:
        targets = [t for t in json.loads(r.read()) if t.get("type") == "page"]
    ws = await websocket_connect(targets[0]["webSocketDebuggerUrl"],
                                 max_message_size=256 * 1024 * 1024)
    ids = iter(range(1, 1 << 30))

    async def Call(method: str, **params):
        key = next(ids)
        await ws.write_message(json.dumps({"id": key, "method": method, "params": params}))
        while True:
            message = await ws.read_message()
            if message is None:
                raise RuntimeError("the DevTools connection closed")
            reply = json.loads(message)
            if reply.get("id") == key:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply["result"]

    try:
        await Call("Emulation.setDeviceMetricsOverride", width=WIDTH, height=HEIGHT,
                   deviceScaleFactor=1, mobile=False)
        await Call("Page.navigate", url=url)
        while True:
            result = await Call("Runtime.evaluate", returnByValue=True,
                                expression=f"(() => {{ try {{ return !!({ready}); }} "
                                           f"catch (e) {{ return false; }} }})()")
            if result.get("result", {}).get("value") is True:
                break
            await asyncio.sleep(0.1)
        await asyncio.sleep(settle_s)
        shot = await Call("Page.captureScreenshot", format="png")
        return shot["data"]
    finally:
        ws.close()


REPLAY_LOADED = "viewer.animator.actions.length > 0"


def ReplayPausedAt(t: float) -> str:
    """The `ready` expression of a `PausedAt(html, t)` page: the frame at t is drawn."""
    return "window.pa10_seeked === true"


def ColourPixels(image: np.ndarray, rgb, *, hue_tolerance: float = 0.06,
                 min_saturation: float = 0.45, min_value: float = 0.25) -> np.ndarray:
    """Pixels of the hue of `rgb` (lit surfaces vary in brightness, not in hue): HSV hue within
    `hue_tolerance` (fraction of the circle), saturation and value above the bounds."""
    from matplotlib.colors import rgb_to_hsv

    hsv = rgb_to_hsv(np.clip(image, 0.0, 1.0))
    h0 = rgb_to_hsv(np.array(rgb[:3], float).reshape(1, 1, 3))[0, 0, 0]
    dh = np.abs(hsv[..., 0] - h0)
    dh = np.minimum(dh, 1.0 - dh)
    return (dh <= hue_tolerance) & (hsv[..., 1] >= min_saturation) & (hsv[..., 2] >= min_value)


def ChangedPixels(a: np.ndarray, b: np.ndarray, threshold: float = 40 / 255) -> np.ndarray:
    """Pixels where two renders differ by more than `threshold` in some channel."""
    return np.abs(a - b).max(axis=2) > threshold
