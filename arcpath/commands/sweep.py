"""``arcpath sweep CASES_FILE``: run many cases as simulations, write one results table.

A thin layer over :mod:`arcpath.sweep` (the case file format is described there).
Locally the cases run on a process pool (``--workers N``, default the CPU
count); ``--scheduler ADDRESS`` runs them on an existing Dask distributed
cluster instead (needs the ``dask`` extra: ``pip install -e '.[dask]'``).

The table goes to ``--out FILE`` (Markdown) or else to standard output,
``--json FILE`` writes the rows as strict JSON (a list, in case order), and a
summary (cases, clean, not clean, errors, wall time) ends standard output.
Each failed case gets one line on stderr.

Exit codes: 0 every case ran and was clean; 4 some case was not clean or
failed with an arcpath error (no path, bad route point: the sweep goes on and
the row says why); 1 some case crashed (a bug: its traceback goes to
stderr, the other cases still ran); 2 bad input before anything ran (the case
file, the options, dask missing for ``--scheduler``, an unreachable
scheduler); 130 on Ctrl-C.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

from arcpath.planner.errors import EXIT_BUG, EXIT_OK, EXIT_RUN_NOT_CLEAN

from .common import make_parent, output_path, whole_number

__all__ = ["add_parser", "run"]

#: Failed cases listed on stderr, at most.
_MAX_LISTED = 20


def add_parser(sub) -> None:
    p = sub.add_parser(
        "sweep",
        help="run many cases (scenes, routes, objectives, controller settings) and tabulate the results",
        description="Run the cases of a case file (TOML or JSON) as simulations, on a local process pool or a "
        "Dask cluster, and write one results table. Exit 0: every case ran clean; 4: some case was not clean "
        "or failed; 1: some case crashed; 2: bad input.",
    )
    p.add_argument("cases", metavar="CASES_FILE", help="the case file (.toml or .json)")
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=whole_number,
        metavar="N",
        help=f"processes of the local pool (default: the CPU count, {os.cpu_count()}); "
        "1 runs the cases in this process",
    )
    where.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on the Dask distributed scheduler at ADDRESS (e.g. tcp://10.0.0.5:8786) "
        "instead; needs the dask extra: pip install -e '.[dask]'",
    )
    p.add_argument(
        "--out",
        metavar="FILE.md",
        type=output_path,
        help="write the results table (Markdown) here instead of standard output",
    )
    p.add_argument(
        "--json", metavar="FILE.json", type=output_path, help="write the rows as JSON (a list, in case order) here"
    )
    p.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="show a progress bar on stderr (default: only on a terminal)",
    )
    p.set_defaults(run=run)


def _write(path: str, text: str) -> None:
    from arcpath.planner.errors import UnsupportedError

    try:
        make_parent(path)
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text)
    except OSError as err:
        raise UnsupportedError(f"cannot write {path}: {err.strerror or err}") from None


def run(args: argparse.Namespace) -> int:
    import importlib

    from arcpath.progress import ProgressBar
    from arcpath.session import plural
    from arcpath.sweep import MissingExtraError, load_cases, results_table, run_sweep, summarize

    if args.scheduler is not None:
        try:  # fail fast, before reading the cases
            importlib.import_module("dask.distributed")
        except ImportError:
            raise MissingExtraError(
                "--scheduler needs dask.distributed, which is not installed: pip install -e '.[dask]'"
            ) from None
    cases = load_cases(args.cases)
    start = time.perf_counter()
    with ProgressBar("sweep", enabled=args.progress) as bar:
        rows = run_sweep(
            cases,
            workers=args.workers,
            scheduler=args.scheduler,
            progress=lambda done, total: bar(done / total, f"{done}/{total} cases"),
        )
    elapsed = time.perf_counter() - start

    table = results_table(rows)
    if args.json:
        _write(args.json, json.dumps(rows, allow_nan=False, indent=1) + "\n")
    if args.out:
        _write(args.out, table)
    else:
        sys.stdout.write(table + "\n")

    s = summarize(rows)
    where = (
        f"on {args.scheduler}"
        if args.scheduler
        else (
            "in this process"
            if (args.workers or os.cpu_count() or 1) == 1 or len(rows) == 1
            else f"on {min(args.workers or os.cpu_count() or 1, len(rows))} local workers"
        )
    )
    crashed = f", {s['crashes']} crashed" if s["crashes"] else ""
    print(
        f"sweep {args.cases}: {plural(s['cases'], 'case')}: {s['clean']} clean, {s['not_clean']} not clean, "
        f"{plural(s['errors'], 'error')}{crashed}"
    )
    print(f"  wall time {elapsed:.2f} s {where} ({s['case_wall_time']:.2f} s of case time)")
    for name, path in (("table", args.out), ("rows (JSON)", args.json)):
        if path:
            print(f"  {name}: {path}")

    failed = [r for r in rows if r["status"] != "ok" or not r["clean"]]
    for r in failed[:_MAX_LISTED]:
        if r["status"] == "ok":
            why = (
                f"not clean: {r['end_reason']}: {r['end_detail']}"
                if not r["reached_goal"]
                else (
                    f"not clean: {r['collisions']} collisions, {r['rollovers']} rollovers, "
                    f"{r['overspeeds']} overspeeds, {r['clearance_violations']} clearance violations"
                )
            )
        else:
            why = f"{r['status']}: {r['error_type']}: {r['error']}"
        print(f"arcpath sweep: case {r['case']} ({r['scene']}: {' -> '.join(r['route'])}): {why}", file=sys.stderr)
    if len(failed) > _MAX_LISTED:
        print(f"arcpath sweep: ... and {len(failed) - _MAX_LISTED} more (see the table)", file=sys.stderr)
    crash = next((r for r in rows if r["status"] == "crash"), None)
    if crash is not None:
        print(f"arcpath sweep: traceback of case {crash['case']}:\n{crash['traceback'].rstrip()}", file=sys.stderr)
        return EXIT_BUG
    return EXIT_RUN_NOT_CLEAN if failed else EXIT_OK
