"""Screenshots of the Rerun viewer for the README: seed O->A and the tour, mid-run and at the end,
the disturbed O->A run at its end, and the bundled 8-robot fleet mid-run and at the end.

Simulates each task with a recording, opens it in a headless Rerun viewer
(:func:`arcpath.sim.recording.look.look`, software Vulkan is enough) and
saves the whole viewer with the time cursor at half the run and at its end:
``docs/viewer-oa-mid.png``, ``docs/viewer-oa-end.png``,
``docs/viewer-tour-mid.png``, ``docs/viewer-tour-end.png``,
``docs/viewer-disturbed-end.png`` (``--disturb
slip=0.05,push=50@0.2,pose=0.05/0.5deg --seed 1``: it rolls over at 23 s),
``docs/viewer-fleet-mid.png`` and ``docs/viewer-fleet-end.png``
(``scenes/cumcm2012.fleet.toml`` with ``agv1`` held 20 s from t = 5 s)
(256-colour PNGs). Prints any view with an error report and any viewer WARN/ERROR that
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
#: The disturbed run: the spec and the seed (the old ``--disturb`` help example, which rolls over).
DISTURBED = ("slip=0.05,push=50@0.2,pose=0.05/0.5deg", 1)
#: The fleet shot: the bundled fleet file and its delay (robot, from s, for s).
FLEET = ("cumcm2012.fleet.toml", ("agv1", 5.0, 20.0))


def _save(png: bytes, target: Path) -> None:
    from PIL import Image

    image = Image.open(io.BytesIO(png)).convert("RGB")
    image.quantize(colors=256, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE).save(target, optimize=True)


def _report(seen) -> None:
    for view in seen.views:
        if view.reports:
            print(f"  view {view.name!r} reports: {view.reports}")
    for level, target_name, message in seen.logs:
        if level in ("WARN", "ERROR") and "Software rasterizer" not in message:
            print(f"  viewer {level} {target_name}: {message[:200]}")


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=REPO / "docs", help="directory for the PNGs (default: docs/)")
    args = ap.parse_args(argv)

    from arcpath.commands.common import DEFAULT_SCENE, resolve_route
    from arcpath.fleet import plan_fleet_file, run_fleet
    from arcpath.planner.plan import Planner
    from arcpath.planner.scene_io import load_scene
    from arcpath.session import simulate_plan
    from arcpath.sim.disturb import parse_disturbance
    from arcpath.sim.fleet import Delay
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
                _save(png, target)
                print(f"{target}: {' -> '.join(labels)} at t = {t:.2f} s of {t_end:.2f} s")
            _report(seen)
        spec, seed = DISTURBED
        labels, points = resolve_route(scene, ["O", "A"])
        task = simulate_plan(
            planner.plan(points, labels=labels),
            rrd_path=Path(tmp) / "disturbed.rrd",
            disturbance=parse_disturbance(spec, seed=seed),
        )
        t_end = task.sim.time + 0.01  # just past the last event (the rollover)
        seen = look(task.recording, [t_end])
        target = args.out / "viewer-disturbed-end.png"
        _save(seen.screenshots[t_end], target)
        print(f"{target}: O -> A disturbed ({spec}, seed {seed}), {task.sim.end_reason} at {task.sim.time:.2f} s")
        _report(seen)
        fleet_file, (robot, t0, hold) = FLEET
        plan = plan_fleet_file(REPO / "scenes" / fleet_file)
        run = run_fleet(plan, delays=[Delay(robot, t0, hold)], rrd=Path(tmp) / "fleet.rrd")
        assert run.recording is not None
        t_end = run.sim.makespan
        seen = look(run.recording, [t_end / 2, t_end], load_timeout=180.0)
        for (t, png), suffix in zip(seen.screenshots.items(), ("mid", "end")):
            target = args.out / f"viewer-fleet-{suffix}.png"
            _save(png, target)
            print(f"{target}: {fleet_file}, {robot} held {hold:g} s from {t0:g} s, at t = {t:.2f} s of {t_end:.2f} s")
        _report(seen)
    return 0


if __name__ == "__main__":
    sys.exit(main())
