#!/usr/bin/env python3
"""The README's Meshcat pictures (docs/images/), rendered in headless Chromium.

    python scripts/meshcat_screenshots.py            # the default run (Fig 9, multi-rate)

- `meshcat_live.png`: the live page while the run goes (paced to half real time, so the
  picture is taken mid-move on a loaded machine), its controls open: the force-target,
  stiffness-scale and null-space sliders, Pause and Stop.
- `replay.png`: the run's `replay.html` at `--replay-time` (mid-move, on the wall), with the
  traced paths and the force arrows.

Each PNG is checked to be under 300 KB.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

MAX_BYTES = 300_000
# Opens Meshcat's panel and every folder in it; true once the Stop button is listed.
CONTROLS_OPEN = ("(viewer.gui.open(), Object.values(viewer.gui.__folders).forEach("
                 "f => f.open()), document.body.innerText.includes('Stop'))")


def run(*, scenario, out_dir: Path, images: Path, live_after_s: float,
        replay_time: float) -> dict:
    """Runs `scenario` with a Meshcat, shoots the live page `live_after_s` of wall clock into
    the run and the replay at `replay_time`; returns {name: size [bytes]}."""
    from pydrake.geometry import Meshcat, MeshcatParams

    from pa10_drake.simulation.runner import Run
    from pa10_drake.viewing import screenshots

    meshcat = Meshcat(MeshcatParams(port=0))
    images.mkdir(parents=True, exist_ok=True)
    live_png = images / "meshcat_live.png"
    errors = []
    url = meshcat.web_url()  # here: Meshcat's methods may only be called from this thread

    def ShootLive():  # Chromium only: Meshcat's own API stays on the main thread
        time.sleep(live_after_s)
        try:
            screenshots.Screenshot(url, live_png, ready=CONTROLS_OPEN,
                                   settle_s=0.3)
        except Exception as e:  # noqa: BLE001 — raised again on the main thread
            errors.append(e)

    shooter = threading.Thread(target=ShootLive, daemon=True)
    shooter.start()
    result = Run(scenario=scenario, meshcat=meshcat, out_dir=out_dir, progress=True)
    shooter.join()
    if errors:
        raise errors[0]
    print(f"run: {result.summary['status']} {result.summary['message']}")
    with tempfile.TemporaryDirectory() as tmp:
        page = Path(tmp) / "replay.html"
        page.write_text(screenshots.PausedAt((out_dir / "replay.html").read_text(),
                                             replay_time))
        screenshots.Screenshot(page, images / "replay.png",
                               ready=screenshots.ReplayPausedAt(replay_time))
    sizes = {p.name: p.stat().st_size for p in (live_png, images / "replay.png")}
    for name, size in sizes.items():
        if size >= MAX_BYTES:
            raise RuntimeError(f"{name}: {size} bytes, above {MAX_BYTES}")
    return sizes


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--images", default=str(REPO / "docs" / "images"))
    parser.add_argument("--out", default=None, help="the run's results folder (default: temp)")
    parser.add_argument("--live-after", type=float, default=10.0,
                        help="[s] of wall clock into the run for the live picture")
    parser.add_argument("--replay-time", type=float, default=5.5,
                        help="[s] of simulated time for the replay picture")
    args = parser.parse_args(argv)

    from pa10_drake.scenario.scenario import LoadScenario
    from scripts.simulate import DefaultScenario

    path, name = DefaultScenario()
    scenario = LoadScenario(filename=path, scenario_name=name,
                            scenario_text="{simulator: {target_realtime_rate: 0.5}}")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(args.out) if args.out else Path(tmp) / "run"
        sizes = run(scenario=scenario, out_dir=out, images=Path(args.images),
                    live_after_s=args.live_after, replay_time=args.replay_time)
    for name, size in sizes.items():
        print(f"{name}: {size / 1000:.0f} kB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
