"""Screenshots of the Rerun viewer for the README: seed O->A and the tour, mid-run and at the end.

Simulates each task with a recording, opens it in a headless Rerun viewer
(:func:`arcpath.sim.recording.look.look`, software Vulkan is enough) and
saves the whole viewer with the time cursor at half the run and at its end:
``docs/viewer-oa-mid.png``, ``docs/viewer-oa-end.png``,
``docs/viewer-tour-mid.png`` and ``docs/viewer-tour-end.png`` (256-colour
PNGs). Prints any view with an error report and any viewer WARN/ERROR that
is not the software-rasterizer notice.

Run: ``.venv/bin/python bench/viewer_screenshots.py [--out docs]``
"""

from __future__ import annotations

import argparse
import io
import os
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:  # run as a script from anywhere
    sys.path.insert(0, str(REPO))

__all__ = ["TASKS", "main"]

#: (file stem, route) of each task shot.
TASKS = (("viewer-oa", ("O", "A")), ("viewer-tour", ("O", "A", "B", "C", "O")))


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=REPO / "docs", help="directory for the PNGs (default: docs/)")
    args = ap.parse_args(argv)

    from PIL import Image

    from arcpath.commands.common import DEFAULT_SCENE, resolve_route
    from arcpath.planner.plan import Planner
    from arcpath.planner.scene_io import load_scene
    from arcpath.session import simulate_plan
    from arcpath.sim.recording.look import look

    scene = load_scene(DEFAULT_SCENE)
    planner = Planner(scene)
    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="arcpath-shots-") as tmp:
        for var in ("HOME", "XDG_CONFIG_HOME", "XDG_DATA_HOME", "XDG_CACHE_HOME", "XDG_RUNTIME_DIR"):
            os.environ[var] = tmp  # the viewer's own files go to the scratch directory
        for stem, route in TASKS:
            labels, points = resolve_route(scene, list(route))
            task = simulate_plan(planner.plan(points, labels=labels), rrd_path=Path(tmp) / f"{stem}.rrd")
            t_end = task.sim.time
            seen = look(task.recording, [t_end / 2, t_end])
            for (t, png), suffix in zip(seen.screenshots.items(), ("mid", "end")):
                target = args.out / f"{stem}-{suffix}.png"
                image = Image.open(io.BytesIO(png)).convert("RGB")
                image.quantize(colors=256, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE).save(
                    target, optimize=True
                )
                print(f"{target}: {' -> '.join(labels)} at t = {t:.2f} s of {t_end:.2f} s")
            for view in seen.views:
                if view.reports:
                    print(f"  view {view.name!r} reports: {view.reports}")
            for level, target_name, message in seen.logs:
                if level in ("WARN", "ERROR") and "Software rasterizer" not in message:
                    print(f"  viewer {level} {target_name}: {message[:200]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
