"""``arcpath replay FILE.rrd``: open a recorded run in the Rerun viewer.

A thin layer over :func:`sim.recording.replay`. Where no display exists it
says how to view the file instead and exits 2; a missing file, or one that is
not a Rerun recording, is exit 2 as well. Otherwise the viewer's exit code.
"""

from __future__ import annotations

import argparse
import pathlib

__all__ = ["RRD_MAGIC", "add_parser", "check_rrd_file", "run"]

#: Every ``.rrd`` file starts with these bytes (followed by a format version digit).
RRD_MAGIC = b"RRF"


def add_parser(sub) -> None:
    p = sub.add_parser(
        "replay",
        help="open a recorded run (.rrd) in the Rerun viewer",
        description="Open a recording written by `arcpath simulate` in the Rerun viewer.",
    )
    p.add_argument("file", metavar="FILE.rrd", help="the recording")
    p.add_argument(
        "--web-viewer",
        action="store_true",
        help="serve the web viewer instead of the native one (runs until interrupted)",
    )
    p.set_defaults(run=run)


def check_rrd_file(text: str) -> pathlib.Path:
    """The recording's path, if it names a readable Rerun file; else a one-line ReplayError."""
    from arcpath.sim.recording import ReplayError

    path = pathlib.Path(text)
    if not path.exists():
        raise ReplayError(f"{path}: no such recording")
    if path.is_dir():
        raise ReplayError(f"{path}: is a directory, expected a .rrd recording")
    if path.suffix.lower() != ".rrd":
        raise ReplayError(f"{path}: expected a Rerun recording ending in .rrd")
    try:
        with path.open("rb") as fh:
            head = fh.read(len(RRD_MAGIC))
    except OSError as err:
        raise ReplayError(f"{path}: cannot read it ({err.strerror or err})") from None
    if head != RRD_MAGIC:
        raise ReplayError(f"{path}: not a Rerun recording (no RRF header)")
    return path


def run(args: argparse.Namespace) -> int:
    from arcpath.sim.recording import replay

    path = check_rrd_file(args.file)
    return replay(path, web=args.web_viewer)
