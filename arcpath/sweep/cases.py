"""Case files: what a sweep runs, read with the scene loader's strictness.

See :mod:`arcpath.sweep` for the format. Every problem in a file is a
:class:`CaseFileError`, one line naming the file and the field (exit code 2).
"""

from __future__ import annotations

import dataclasses
import json
import os
import pathlib
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from arcpath.controllers.params import PursuitParams
from arcpath.planner.errors import InputFileError, SceneError, UnsupportedError
from arcpath.planner.generate import RandomSceneParams, random_scene
from arcpath.planner.scene import Scene
from arcpath.planner.scene_io import load_scene, parse_scene, read_input_text
from arcpath.sim.disturb import Disturbance
from arcpath.sim.params import RobotParams, SimParams
from arcpath.sim.walkers import WalkerParams

__all__ = [
    "MAX_CASES",
    "MAX_CASE_FILE_CHARS",
    "OBJECTIVES",
    "Case",
    "CaseFileError",
    "build_scene",
    "load_cases",
    "parse_cases",
]

#: The objectives a case may ask for.
OBJECTIVES = ("length", "time")
#: Most cases one file may expand into.
MAX_CASES: int = 1_000_000
#: Largest case file accepted (characters).
MAX_CASE_FILE_CHARS: int = 8_000_000

_OVERRIDES = (
    ("pursuit", PursuitParams),
    ("robot", RobotParams),
    ("sim", SimParams),
    ("disturb", Disturbance),
)
_TOP_KEYS = ("case", "random")
_CASE_KEYS = ("id", "scene", "random_scene", "route", "objective", "pursuit", "robot", "sim", "disturb")
_SCENE_PARAM_KEYS = ("obstacles", "seed", "size", "clearance", "min_turn_radius", "point_margin")
_RANDOM_KEYS = ("floors", *_SCENE_PARAM_KEYS, "routes", "objectives", "pursuit", "robot", "sim", "disturb")


class CaseFileError(InputFileError):
    """A case file is unusable; the message names the file and the field, e.g.
    ``sweep.toml: case[2].pursuit.lookahead_gain: expected a number, got "fast"``."""


class _FieldError(ValueError):
    """A bad value of one field (``field`` relative to the case), raised by :class:`Case`."""

    def __init__(self, field_name: str, message: str) -> None:
        self.field = field_name
        self.detail = message
        super().__init__(f"{field_name}: {message}")


# ----------------------------------------------------------------------------
# Cases
# ----------------------------------------------------------------------------


def _show(value: Any) -> str:
    text = json.dumps(value) if isinstance(value, (str, bool, int, float, type(None))) else repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _annotation_kind(annotation: Any) -> str:
    """``"bool"``, ``"int"``, ``"float"`` or ``"float?"`` (float or None) for a parameter field."""
    text = annotation if isinstance(annotation, str) else getattr(annotation, "__name__", str(annotation))
    text = text.replace(" ", "")
    if text == "bool":
        return "bool"
    if text == "int":
        return "int"
    if text in ("float|None", "None|float", "Optional[float]"):
        return "float?"
    return "float"


def _check_value(kind: str, name: str, value: Any) -> None:
    if kind == "bool":
        if not isinstance(value, bool):
            raise _FieldError(name, f"expected true or false, got {_show(value)}")
    elif kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise _FieldError(name, f"expected an integer, got {_show(value)}")
    elif kind == "float?" and value is None:
        return
    elif isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _FieldError(name, f"expected a number, got {_show(value)}")


def _build_params(what: str, cls: type, overrides: Mapping[str, Any]) -> Any:
    """``cls(**overrides)``, every key and value type checked first; a :class:`_FieldError` naming
    ``what.key`` (or ``what`` for a range check of the dataclass) otherwise."""
    if not isinstance(overrides, Mapping):
        raise _FieldError(what, f"expected a table of {cls.__name__} fields, got {_show(overrides)}")
    kinds = {f.name: _annotation_kind(f.type) for f in dataclasses.fields(cls) if f.init}
    for key, value in overrides.items():
        if key not in kinds:
            raise _FieldError(f"{what}.{key}", f"unknown {cls.__name__} field (known: {', '.join(kinds)})")
        _check_value(kinds[key], f"{what}.{key}", value)
    try:
        return cls(**overrides)
    except ValueError as err:
        raise _FieldError(what, str(err)) from None


def _random_label(params: RandomSceneParams) -> str:
    return f"random-{params.obstacles}-{params.seed}"


@dataclass(frozen=True, slots=True)
class Case:
    """One task of a sweep.

    Attributes
    ----------
    scene : str or RandomSceneParams
        A scene file's path, or the parameters of a random floor (made with
        :func:`planner.generate.random_scene` where the case runs).
    route : tuple of str
        The route points in order (at least two): point names of the scene or ``"x,y"`` (u).
    objective : ``"length"`` or ``"time"``
    pursuit, robot, sim : dict
        Overrides of :class:`~controllers.params.PursuitParams`,
        :class:`~sim.params.RobotParams` and :class:`~sim.params.SimParams`
        fields; checked by building the dataclasses (a ValueError otherwise),
        which are kept as ``pursuit_params``, ``robot_params`` and ``sim_params``.
    id : str
        The case's name in the results (:func:`load_cases` numbers them ``"1"``, ``"2"``, ...).
    scene_text : str or None
        The scene file's TOML text, read once where the cases are made; when
        given, the case never reads ``scene`` (it only names the text in
        messages), so it runs where the file does not exist.
    disturb : dict
        Overrides of :class:`~sim.disturb.Disturbance` fields (seeded wheel
        slip, lateral pushes and pose noise; none by default), kept as
        ``disturb_params``.
    walkers : dict
        :class:`~sim.walkers.WalkerParams` fields (``count``, ``seed``, ...):
        random walkers put on the floor where the case runs (none by default),
        kept as ``walker_params`` (None without walkers).

    A Case pickles and hashes (its overrides by value).
    """

    scene: str | RandomSceneParams
    route: tuple[str, ...]
    objective: str = "length"
    pursuit: Mapping[str, Any] = field(default_factory=dict)
    robot: Mapping[str, Any] = field(default_factory=dict)
    sim: Mapping[str, Any] = field(default_factory=dict)
    id: str = ""
    scene_text: str | None = field(default=None, repr=False)
    disturb: Mapping[str, Any] = field(default_factory=dict)
    pursuit_params: PursuitParams = field(init=False, repr=False, compare=False, default=PursuitParams())
    robot_params: RobotParams = field(init=False, repr=False, compare=False, default=RobotParams())
    sim_params: SimParams = field(init=False, repr=False, compare=False, default=SimParams())
    disturb_params: Disturbance = field(init=False, repr=False, compare=False, default=Disturbance())
    walkers: Mapping[str, Any] = field(default_factory=dict)
    walker_params: WalkerParams | None = field(init=False, repr=False, compare=False, default=None)

    def __post_init__(self) -> None:
        if isinstance(self.scene, os.PathLike):
            object.__setattr__(self, "scene", os.fspath(self.scene))
        if not isinstance(self.scene, (str, RandomSceneParams)):
            raise _FieldError("scene", f"expected a scene file's path or RandomSceneParams, got {_show(self.scene)}")
        if self.scene_text is not None and not isinstance(self.scene_text, str):
            raise _FieldError("scene_text", f"expected the scene's TOML text, got {_show(self.scene_text)}")
        if isinstance(self.route, str) or not isinstance(self.route, Sequence):
            raise _FieldError("route", f'expected a list of point names or "x,y", got {_show(self.route)}')
        route = tuple(self.route)
        for k, token in enumerate(route, 1):
            if not isinstance(token, str) or not token:
                raise _FieldError(f"route[{k}]", f'expected a point name or "x,y", got {_show(token)}')
        if len(route) < 2:
            raise _FieldError("route", f"needs at least two points, got {len(route)}")
        object.__setattr__(self, "route", route)
        if self.objective not in OBJECTIVES:
            raise _FieldError("objective", f"expected one of {', '.join(OBJECTIVES)}, got {_show(self.objective)}")
        if not isinstance(self.id, str):
            raise _FieldError("id", f"expected a string, got {_show(self.id)}")
        for name, cls in _OVERRIDES:
            overrides = getattr(self, name)
            params = _build_params(name, cls, overrides)
            object.__setattr__(self, name, dict(overrides))
            object.__setattr__(self, f"{name}_params", params)
        if not isinstance(self.walkers, Mapping):
            raise _FieldError("walkers", f"expected a table of WalkerParams fields, got {_show(self.walkers)}")
        walkers: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v for k, v in self.walkers.items()}
        object.__setattr__(self, "walkers", walkers)
        if walkers:
            try:
                object.__setattr__(self, "walker_params", WalkerParams(**walkers))
            except (TypeError, ValueError) as err:
                raise _FieldError("walkers", str(err)) from None

    def __hash__(self) -> int:
        return hash(
            (
                self.scene,
                self.route,
                self.objective,
                self.id,
                self.scene_text,
                *(tuple(sorted(getattr(self, name).items())) for name, _ in _OVERRIDES),
                tuple(sorted(self.walkers.items())),
            )
        )

    @property
    def scene_label(self) -> str:
        """The scene's name before it is built: the path, or ``random-<obstacles>-<seed>``."""
        return _random_label(self.scene) if isinstance(self.scene, RandomSceneParams) else self.scene

    @property
    def params(self) -> dict[str, Any]:
        """The overrides as one flat dict, e.g. ``{"pursuit.lookahead_gain": 0.6}``."""
        return {f"{name}.{k}": v for name, _ in _OVERRIDES for k, v in sorted(getattr(self, name).items())}


def build_scene(case: Case) -> Scene:
    """The case's scene: generated, parsed from ``scene_text``, or loaded from the file.

    Raises
    ------
    SceneError : the scene file (or text) is unusable
    UnsupportedError : the random floor cannot be made (too crowded to place its points)
    """
    if isinstance(case.scene, RandomSceneParams):
        try:
            return random_scene(case.scene)
        except ValueError as err:
            raise UnsupportedError(f"{_random_label(case.scene)}: {err}") from None
    if case.scene_text is not None:
        return parse_scene(case.scene_text, case.scene)
    return load_scene(case.scene)


# ----------------------------------------------------------------------------
# Case files
# ----------------------------------------------------------------------------


def _require_table(source: str, name: str, value: Any) -> dict:
    if not isinstance(value, dict):
        raise CaseFileError(source, name, f"expected a table, got {_show(value)}")
    return value


def _reject_unknown(source: str, prefix: str, table: dict, allowed: tuple[str, ...]) -> None:
    for key in table:
        if key not in allowed:
            raise CaseFileError(source, f"{prefix}{key}", f"unknown key (known: {', '.join(allowed)})")


def _required(source: str, prefix: str, table: dict, key: str) -> Any:
    if key not in table:
        raise CaseFileError(source, f"{prefix}{key}", "missing")
    return table[key]


def _tables(source: str, name: str, value: Any) -> list[dict]:
    """``[name]`` or ``[[name]]``: one table or a list of tables."""
    items = [value] if isinstance(value, dict) else value
    if not isinstance(items, list):
        raise CaseFileError(source, name, f"expected a table or a list of tables, got {_show(value)}")
    for k, item in enumerate(items, 1):
        _require_table(source, f"{name}[{k}]", item)
    return items


def _scene_params(source: str, field_name: str, table: dict) -> RandomSceneParams:
    prefix = f"{field_name}." if field_name else ""
    values = {}
    for key in _SCENE_PARAM_KEYS:
        if key not in table:
            continue
        value = table[key]
        kind = "int" if key in ("obstacles", "seed") else "float"
        try:
            _check_value(kind, key, value)
        except _FieldError as err:
            raise CaseFileError(source, prefix + key, err.detail) from None
        values[key] = value
    if "obstacles" not in values:
        raise CaseFileError(source, prefix + "obstacles", "missing")
    try:
        return RandomSceneParams(**values)
    except ValueError as err:
        raise CaseFileError(source, field_name or "random", str(err)) from None


def _make_case(source: str, prefix: str, **kwargs: Any) -> Case:
    try:
        return Case(**kwargs)
    except _FieldError as err:
        raise CaseFileError(source, prefix + err.field, err.detail) from None


def _scene_text(source: str, field_name: str, path: str, cache: dict[str, str]) -> str:
    """The scene file's text, validated by parsing it (once per path)."""
    if path not in cache:
        try:
            load_scene(path)
        except SceneError as err:
            raise CaseFileError(source, field_name, str(err)) from None
        cache[path] = pathlib.Path(path).read_text(encoding="utf-8")
    return cache[path]


def _overrides(source: str, prefix: str, table: dict) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name, _ in _OVERRIDES:
        if name in table:
            out[name] = _require_table(source, prefix + name, table[name])
    return out


def _single_case(source: str, base: pathlib.Path, k: int, table: dict, cache: dict[str, str]) -> Case:
    prefix = f"case[{k}]."
    _reject_unknown(source, prefix, table, _CASE_KEYS)
    if ("scene" in table) == ("random_scene" in table):
        raise CaseFileError(source, f"case[{k}]", "give exactly one of scene (a file) and random_scene (a table)")
    if "scene" in table:
        path = table["scene"]
        if not isinstance(path, str) or not path:
            raise CaseFileError(source, prefix + "scene", f"expected a scene file's path, got {_show(path)}")
        scene_path = os.path.join(base, path) if str(base) != "." else path
        scene: str | RandomSceneParams = scene_path
        text = _scene_text(source, prefix + "scene", scene_path, cache)
    else:
        spec = _require_table(source, prefix + "random_scene", table["random_scene"])
        _reject_unknown(source, prefix + "random_scene.", spec, _SCENE_PARAM_KEYS)
        scene, text = _scene_params(source, prefix + "random_scene", spec), None
    case_id = table.get("id", str(k))
    return _make_case(
        source,
        prefix,
        scene=scene,
        scene_text=text,
        route=_required(source, prefix, table, "route"),
        objective=table.get("objective", "length"),
        id=case_id,
        **_overrides(source, prefix, table),
    )


def _generated_cases(source: str, k: int, count: int, table: dict, first_id: int) -> list[Case]:
    prefix = f"random[{k}]." if count > 1 else "random."
    _reject_unknown(source, prefix, table, _RANDOM_KEYS)
    floors = _required(source, prefix, table, "floors")
    if isinstance(floors, bool) or not isinstance(floors, int) or floors < 1:
        raise CaseFileError(source, prefix + "floors", f"expected an integer >= 1, got {_show(floors)}")
    params = _scene_params(source, prefix.rstrip("."), table)
    routes = _required(source, prefix, table, "routes")
    if not isinstance(routes, list) or not routes:
        raise CaseFileError(source, prefix + "routes", f"expected a non-empty list of routes, got {_show(routes)}")
    objectives = table.get("objectives", ["length"])
    if not isinstance(objectives, list) or not objectives:
        raise CaseFileError(
            source, prefix + "objectives", f"expected a non-empty list of objectives, got {_show(objectives)}"
        )
    overrides = _overrides(source, prefix, table)
    total = floors * len(routes) * len(objectives)
    if first_id - 1 + total > MAX_CASES:
        raise CaseFileError(source, prefix + "floors", f"too many cases: {first_id - 1 + total} (limit {MAX_CASES})")
    # Check every route and objective once, on the first floor, before expanding.
    for r, route in enumerate(routes, 1):
        for o, objective in enumerate(objectives, 1):
            try:
                Case(scene=params, route=route, objective=objective, **overrides)
            except _FieldError as err:
                if err.field.startswith("route"):  # "route" or "route[k]"
                    name = f"routes[{r}]" + err.field[len("route") :]
                elif err.field == "objective":
                    name = f"objectives[{o}]"
                else:
                    name = err.field
                raise CaseFileError(source, prefix + name, err.detail) from None
    cases = []
    n = first_id
    for floor in range(floors):
        scene = dataclasses.replace(params, seed=params.seed + floor)
        for route in routes:
            for objective in objectives:
                cases.append(Case(scene=scene, route=route, objective=objective, id=str(n), **overrides))
                n += 1
    return cases


def parse_cases(data: Any, source: str = "<cases>", base: str | os.PathLike = ".") -> list[Case]:
    """The cases of a parsed case file ``data`` (a dict); scene paths are relative to ``base``.

    Raises :class:`CaseFileError` naming ``source`` and the field.
    """
    if not isinstance(data, dict):
        raise CaseFileError(source, "", f"expected a table (an object) at the top level, got {_show(data)}")
    _reject_unknown(source, "", data, _TOP_KEYS)
    if not data:
        raise CaseFileError(source, "", "no cases: give [[case]] tables and/or a [random] generator")
    base = pathlib.Path(base)
    cache: dict[str, str] = {}
    singles = _tables(source, "case", data.get("case", []))
    if len(singles) > MAX_CASES:
        raise CaseFileError(source, "case", f"too many cases: {len(singles)} (limit {MAX_CASES})")
    cases = [_single_case(source, base, k, table, cache) for k, table in enumerate(singles, 1)]
    generators = _tables(source, "random", data.get("random", []))
    for k, table in enumerate(generators, 1):
        cases += _generated_cases(source, k, len(generators), table, len(cases) + 1)
    if not cases:
        raise CaseFileError(source, "", "no cases: give [[case]] tables and/or a [random] generator")
    seen: dict[str, int] = {}
    for k, case in enumerate(cases, 1):
        if case.id in seen:
            where = f"case[{k}].id" if k <= len(singles) else "case ids"
            raise CaseFileError(source, where, f"duplicate id {_show(case.id)} (also case {seen[case.id]})")
        seen[case.id] = k
    return cases


def load_cases(path: str | os.PathLike) -> list[Case]:
    """Read, check and expand the case file at ``path`` (``.toml`` or ``.json``).

    Scene paths in the file are relative to its directory. Every scene file is
    read and validated here (once per path) and its text kept in the cases.

    Raises
    ------
    CaseFileError : one line naming the file and the field (exit code 2)
    """
    source = os.fspath(path)
    suffix = pathlib.PurePath(source).suffix.lower()
    if suffix not in (".toml", ".json"):
        raise CaseFileError(source, "", "expected a case file ending in .toml or .json")
    text = read_input_text(source, MAX_CASE_FILE_CHARS, CaseFileError, "case file")
    if len(text) > MAX_CASE_FILE_CHARS:
        raise CaseFileError(source, "", f"too large: {len(text)} characters (limit {MAX_CASE_FILE_CHARS})")
    try:
        if suffix == ".json":
            data = json.loads(text, parse_constant=_reject_constant)
        else:
            data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise CaseFileError(source, "", f"invalid TOML: {' '.join(str(err).split())}") from None
    except json.JSONDecodeError as err:
        raise CaseFileError(source, "", f"invalid JSON: {err.msg} at line {err.lineno} column {err.colno}") from None
    except ValueError as err:
        raise CaseFileError(source, "", f"invalid JSON: {err}") from None
    except RecursionError:
        raise CaseFileError(source, "", "values nested too deeply") from None
    return parse_cases(data, source, pathlib.Path(source).parent)


def _reject_constant(token: str) -> None:
    raise ValueError(f"{token} is not a number")
