"""Type-check ``arcpath`` as it is installed, not as the repository lays it out.

The repository keeps one folder per stage at its top level (``planner/``,
``controllers/``, ``sim/``, ``scenes/``) and setuptools installs each as a
subpackage of ``arcpath`` (``[tool.setuptools.package-dir]``). Run on the
folders, mypy cannot resolve ``arcpath.planner`` (``ignore_missing_imports``
turns every such import into ``Any``), so no type crossed a package boundary
unchecked. This script builds the installed layout out of symbolic links
(``build/typecheck/arcpath/``: the files of ``arcpath/`` and a link for each
subpackage; the package-dir mapping is read from ``pyproject.toml``, so a new
subpackage needs no edit here) and runs mypy on the package ``arcpath``
there, with the ``[tool.mypy]`` settings of ``pyproject.toml``. Reported paths
are mapped back to the repository's files.

Run by ``make check``::

    python tools/typecheck.py          # exit status: mypy's
    python tools/typecheck.py --tree   # build the tree, print its path, no mypy
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

__all__ = ["build_tree", "main", "package_dirs"]

REPO = Path(__file__).resolve().parents[1]
PACKAGE = "arcpath"


def package_dirs(pyproject: Path = REPO / "pyproject.toml") -> dict[str, str]:
    """Import name -> repository folder, for every package setuptools installs (its package-dir)."""
    cfg = tomllib.loads(pyproject.read_text())["tool"]["setuptools"]
    dirs = dict(cfg.get("package-dir", {}))
    for name in cfg["packages"]:  # packages not remapped live where their name says
        if name not in dirs:
            parent, _, leaf = name.rpartition(".")
            dirs[name] = f"{dirs[parent]}/{leaf}" if parent in dirs else name.replace(".", "/")
    return dirs


def build_tree(dest: Path) -> dict[Path, Path]:
    """The installed layout of ``arcpath`` under ``dest`` (replaced), as links into the
    repository; returns {link in the tree: repository path} for mapping messages back."""
    if dest.exists():
        shutil.rmtree(dest)
    dest.mkdir(parents=True)
    links: dict[Path, Path] = {}
    dirs = package_dirs()
    # Parents first; a subpackage's folder is skipped by its parent and filled by its own entry.
    for name in sorted(dirs, key=lambda n: n.count(".")):
        src = REPO / dirs[name]
        where = dest.joinpath(*name.split("."))
        where.mkdir(parents=True, exist_ok=True)
        for item in sorted(src.iterdir()):
            if item.name == "__pycache__":
                continue
            sub = f"{name}.{item.name}"
            if item.is_dir() and sub in dirs:
                continue  # a subpackage: placed by its own entry
            link = where / item.name
            if not link.exists():
                link.symlink_to(item, target_is_directory=item.is_dir())
                links[link] = item
    return links


def _repo_path(text: str, tree: Path) -> str:
    """``text`` with every path inside ``tree`` replaced by the repository file it links to."""
    pattern = re.compile(re.escape(str(tree)) + r"/[^\s:]+")

    def to_repo(path: str) -> str:
        try:
            return str(Path(path).resolve().relative_to(REPO))
        except ValueError:
            return path

    out = pattern.sub(lambda m: to_repo(m.group(0)), text)
    # mypy prints paths relative to its working directory (the tree's root); a
    # mapped path may itself start with "arcpath/" (the app's own files), so
    # this second pass maps each once and does not recurse
    rel = re.compile(r"^(" + re.escape(PACKAGE) + r"/[^\s:]+)", re.MULTILINE)
    return rel.sub(lambda m: to_repo(str(tree / m.group(1))), out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tree", action="store_true", help="build the tree, print its path and exit")
    args = ap.parse_args(argv)
    root = REPO / "build" / "typecheck"
    build_tree(root)
    if args.tree:
        print(root)
        return 0
    cmd = [
        sys.executable,
        "-m",
        "mypy",
        "--config-file",
        str(REPO / "pyproject.toml"),
        "--cache-dir",
        str(REPO / ".mypy_cache" / "installed"),
        "-p",
        PACKAGE,
    ]
    proc = subprocess.run(cmd, cwd=root, capture_output=True, text=True, env=dict(os.environ, MYPYPATH=str(root)))
    sys.stdout.write(_repo_path(proc.stdout, root))
    sys.stderr.write(_repo_path(proc.stderr, root))
    return proc.returncode


if __name__ == "__main__":
    sys.exit(main())
