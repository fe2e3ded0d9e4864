"""The wheel a user installs: built from a clean clone, installed into a fresh
venv (not editable) and used from another folder.

The fresh venv gets its third-party packages from the test's own environment
(links to them, never to arcpath), so the test installs nothing from the
network but builds and installs arcpath exactly as ``pip install`` would.
"""

from __future__ import annotations

import json
import os
import pathlib
import shutil
import subprocess
import sys
import sysconfig
import zipfile

import pytest

from .common import REPO

#: What installing the wheel may add to site-packages.
OURS = {"arcpath"}


def _run(*cmd: str | os.PathLike, cwd: pathlib.Path, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    res = subprocess.run(
        [str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout, check=False
    )
    if res.returncode != 0:
        pytest.fail(f"{' '.join(map(str, cmd))} exited {res.returncode}:\n{res.stderr[-3000:]}")
    return res


def _link_dependencies(into: pathlib.Path) -> None:
    """Links to every installed distribution of this environment except arcpath."""
    into.mkdir()
    sites = [pathlib.Path(p) for p in sys.path if pathlib.Path(p).name in ("site-packages", "dist-packages")]
    for site in dict.fromkeys([pathlib.Path(sysconfig.get_paths()["purelib"]), *sites]):
        for entry in site.iterdir() if site.is_dir() else ():
            name = entry.name.lower()
            if name.startswith(("arcpath", "__editable__")) or name.endswith(".pth") or (into / entry.name).exists():
                continue
            (into / entry.name).symlink_to(entry)


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> dict:
    if shutil.which("git") is None or not (REPO / ".git").exists():
        pytest.skip("needs git and a git checkout to clone from")
    root = tmp_path_factory.mktemp("wheel")
    src = root / "src"
    _run("git", "clone", "--quiet", "--no-local", REPO, src, cwd=root)
    _run(sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "-w", root / "dist", src, cwd=root)
    (wheel,) = (root / "dist").glob("arcpath-*.whl")
    venv = root / "venv"
    _run(sys.executable, "-m", "venv", "--without-pip", venv, cwd=root)
    python = venv / "bin" / "python"
    site = pathlib.Path(
        _run(python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])", cwd=root).stdout.strip()
    )
    _link_dependencies(root / "deps")
    (site / "_arcpath_test_deps.pth").write_text(f"{root / 'deps'}\n", encoding="utf-8")
    before = set(p.name for p in site.iterdir())
    _run(sys.executable, "-m", "pip", "--python", python, "install", "--quiet", "--no-deps", wheel, cwd=root)
    added = set(p.name for p in site.iterdir()) - before
    away = root / "elsewhere"
    away.mkdir()
    return {"wheel": wheel, "venv": venv, "python": python, "added": added, "cwd": away}


def test_wheel_holds_one_package_with_every_module_and_the_scenes(installed):
    names = zipfile.ZipFile(installed["wheel"]).namelist()
    tops = {n.split("/")[0] for n in names if not n.split("/")[0].endswith(".dist-info")}
    assert tops == OURS
    tracked = _run("git", "ls-files", "planner", "controllers", "sim", "scenes", "arcpath", cwd=REPO).stdout.split()
    shipped = [f for f in tracked if f.endswith((".py", ".toml", "py.typed"))]
    missing = [f for f in shipped if f"arcpath/{f}" not in names and f not in names]
    assert shipped and missing == []


def test_installing_adds_arcpath_and_nothing_else(installed):
    assert {n for n in installed["added"] if not n.endswith(".dist-info") and n != "__pycache__"} == OURS
    assert [n for n in installed["added"] if n.endswith(".dist-info")] == [
        n for n in installed["added"] if n.startswith("arcpath-") and n.endswith(".dist-info")
    ]


def test_installed_cli_plans_the_seed_from_another_folder(installed):
    out = _run(installed["venv"] / "bin" / "arcpath", "plan", "--route", "O", "B", "--json", cwd=installed["cwd"])
    plan = json.loads(out.stdout)
    assert round(plan["length"], 4) == 853.7001 and plan["route"] == ["O", "B"]


def test_installed_library_plans_and_simulates_the_readme_lines(installed):
    code = (
        "import json, arcpath\n"
        "scene = arcpath.load_scene()\n"
        "plan = arcpath.plan(scene, ['O', 'B'])\n"
        "run = arcpath.simulate(plan, rrd=None)\n"
        "print(json.dumps([arcpath.__file__, plan.length, run.reached_goal, run.collisions, run.rollovers,"
        " run.min_clearance]))\n"
    )
    where, length, reached, collisions, rollovers, clearance = json.loads(
        _run(installed["python"], "-c", code, cwd=installed["cwd"]).stdout
    )
    assert pathlib.Path(where).is_relative_to(installed["venv"])
    assert round(length, 4) == 853.7001 and reached and collisions == 0 and rollovers == 0
    assert clearance > 9.9
