"""Reading a recording back from its ``.rrd`` file (for tests, reports and other tools)."""

from __future__ import annotations

import math
import mmap
import os
import pathlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
from rerun.chunk import RrdReader

from .names import SIM_TIMELINE

__all__ = ["RecordingSummary", "TextRow", "entity_path", "read_recording"]


@dataclass(frozen=True, slots=True)
class TextRow:
    """One TextLog row: time (s, ``nan`` if static), level and text."""

    t: float
    level: str
    text: str


def entity_path(path: str) -> str:
    """Canonical entity path: a leading ``/``, no trailing one."""
    return "/" + str(path).strip("/")


@dataclass(frozen=True, slots=True)
class RecordingSummary:
    """What an ``.rrd`` file holds, read back with :class:`rerun.chunk.RrdReader`.

    Attributes
    ----------
    path : file read
    application_id, recording_id : str
        Of the (first) recording store.
    blueprints : int
        Blueprint stores in the file.
    entities : tuple of str
        Entity paths (``/world/robot``...), sorted.
    components : mapping entity -> tuple of component ids (``Points2D:positions``...)
    rows : mapping entity -> int
        Rows on the ``sim_time`` timeline (static rows not counted).
    time_points : mapping entity -> int
        Distinct ``sim_time`` values.
    static_entities : frozenset of str
        Entities with any static row.
    views : tuple of (kind, name, origin)
        Views of the last blueprint (the one the viewer shows), e.g. ``("3D", "Map", "/world")``.
    chunk_order : tuple of (entity, is_static)
        The recording's chunks in file order (what a viewer streaming the
        file sees first).
    view_settings : mapping view name -> mapping component -> value
        Each view's blueprint properties as stored, e.g.
        ``view_settings["Clearance (u)"]["ScalarAxis:range"] == [[0.0, 40.0]]``.
    """

    path: pathlib.Path
    application_id: str
    recording_id: str
    blueprints: int
    entities: tuple[str, ...]
    components: Mapping[str, tuple[str, ...]]
    rows: Mapping[str, int]
    time_points: Mapping[str, int]
    static_entities: frozenset[str]
    views: tuple[tuple[str, str, str], ...]
    view_settings: Mapping[str, Mapping[str, Any]]
    chunk_order: tuple[tuple[str, bool], ...]
    _batches: Mapping[str, tuple[pa.RecordBatch, ...]] = field(repr=False, compare=False)

    def has(self, entity: str) -> bool:
        """Whether ``entity`` (with or without the leading ``/``) is in the file."""
        return entity_path(entity) in self.components

    def column(self, entity: str, component: str) -> tuple[np.ndarray, np.ndarray, pa.Array]:
        """One component of one entity over time.

        Returns
        -------
        t : (R,) s, ``nan`` for static rows; rows sorted by time (static first)
        lengths : (R,) int, instances in each row
        values : pyarrow array of all instances, row after row
        """
        ent = entity_path(entity)
        if ent not in self._batches:
            raise KeyError(f"{ent}: not in {self.path} (entities: {', '.join(self.entities)})")
        ts, lens, vals = [], [], []
        for batch in self._batches[ent]:
            names = batch.schema.names
            if component not in names:
                continue
            col = batch.column(names.index(component))
            keep = np.asarray(col.is_valid())
            if not keep.any():
                continue
            if SIM_TIMELINE in names:
                tcol = batch.column(names.index(SIM_TIMELINE)).cast(pa.int64())
                t = tcol.to_numpy(zero_copy_only=False).astype(float) / 1e9
            else:
                t = np.full(batch.num_rows, np.nan)
            col = col.filter(pa.array(keep))
            ts.append(t[keep])
            lens.append(np.asarray(pc.list_value_length(col).to_numpy(zero_copy_only=False), dtype=int))
            vals.append(col.flatten())
        if not ts:
            raise KeyError(f"{ent}: no {component!r} (has {', '.join(self.components[ent])})")
        t = np.concatenate(ts)
        lengths = np.concatenate(lens)
        values = pa.concat_arrays(vals)
        order = np.argsort(np.where(np.isnan(t), -np.inf, t), kind="stable")
        if np.any(order != np.arange(order.size)):
            starts = np.concatenate([[0], np.cumsum(lengths)[:-1]])
            pieces = [np.arange(starts[i], starts[i] + lengths[i]) for i in order]
            take: np.ndarray | list[int] = np.concatenate(pieces) if order.size else []
            values = values.take(pa.array(take, type=pa.int64()))
            t, lengths = t[order], lengths[order]
        return t, lengths, values

    def scalars(self, entity: str) -> tuple[np.ndarray, np.ndarray]:
        """Temporal ``Scalars`` rows of ``entity``: (t in s, values), sorted by time."""
        t, lengths, values = self.column(entity, "Scalars:scalars")
        temporal = ~np.isnan(t)
        if np.any(lengths != 1):
            raise ValueError(f"{entity_path(entity)}: expected one scalar per row")
        v = values.to_numpy(zero_copy_only=False).astype(float)
        return t[temporal], v[temporal]

    def static_scalar(self, entity: str) -> float:
        """The static ``Scalars`` value of ``entity`` (e.g. ``plan/time``)."""
        t, lengths, values = self.column(entity, "Scalars:scalars")
        static = np.flatnonzero(np.isnan(t))
        if static.size == 0:
            raise KeyError(f"{entity_path(entity)}: no static scalar")
        starts = np.concatenate([[0], np.cumsum(lengths)[:-1]])
        return float(values[int(starts[static[-1]])].as_py())

    def positions(
        self, entity: str = "world/robot", component: str = "Points3D:positions"
    ) -> tuple[np.ndarray, np.ndarray]:
        """One-point-per-row temporal positions: (t in s, (R, 2) u).

        The map is the z = 0 plane: 3D positions must have z = 0 (a ValueError
        otherwise) and come back as (x, y).
        """
        t, lengths, values = self.column(entity, component)
        temporal = ~np.isnan(t)
        if np.any(lengths[temporal] != 1):
            raise ValueError(f"{entity_path(entity)}: expected one position per row")
        starts = np.concatenate([[0], np.cumsum(lengths)[:-1]]).astype(int)
        xy = _plane(values.flatten().to_numpy(zero_copy_only=False), values.type.list_size, entity)
        return t[temporal], xy[starts[temporal]]

    def strips(self, entity: str) -> tuple[np.ndarray, list[list[np.ndarray]]]:
        """``LineStrips3D`` rows of ``entity``: (t in s, per row a list of (N, 2) polylines).

        The points of an entity lie at one height (z = 0, or just under it for
        the trail); only x and y come back.
        """
        t, lengths, values = self.column(entity, "LineStrips3D:strips")
        points = values.flatten()
        flat = _plane(points.flatten().to_numpy(zero_copy_only=False), points.type.list_size, entity, z=None)
        per_strip = np.asarray(pc.list_value_length(values).to_numpy(zero_copy_only=False), dtype=int)
        strip_ends = np.cumsum(per_strip)
        out, k = [], 0
        for n in lengths:
            row = []
            for j in range(k, k + int(n)):
                row.append(flat[strip_ends[j] - per_strip[j] : strip_ends[j]])
            out.append(row)
            k += int(n)
        return t, out

    def texts(self, entity: str = "events") -> list[TextRow]:
        """``TextLog`` rows of ``entity`` in time order (static rows first)."""
        ent = entity_path(entity)
        if ent not in self._batches:
            raise KeyError(f"{ent}: not in {self.path} (entities: {', '.join(self.entities)})")
        out: list[TextRow] = []
        for batch in self._batches[ent]:
            names = batch.schema.names
            if "TextLog:text" not in names:
                continue
            texts = batch.column(names.index("TextLog:text")).to_pylist()
            levels = (
                batch.column(names.index("TextLog:level")).to_pylist()
                if "TextLog:level" in names
                else [None] * batch.num_rows
            )
            if SIM_TIMELINE in names:
                tcol = batch.column(names.index(SIM_TIMELINE)).cast(pa.int64())
                t = tcol.to_numpy(zero_copy_only=False).astype(float) / 1e9
            else:
                t = np.full(batch.num_rows, np.nan)
            for ti, tx, lv in zip(t, texts, levels):
                for k, text in enumerate(tx or []):
                    level = lv[k] if lv and k < len(lv) else (lv[0] if lv else "")
                    out.append(TextRow(float(ti), str(level), str(text)))
        out.sort(key=lambda r: -math.inf if math.isnan(r.t) else r.t)
        return out


def _plane(flat: np.ndarray, dim: int, entity: str, z: float | None = 0.0) -> np.ndarray:
    """Flat coordinates of ``dim``-D points to (N, 2).

    3D points must lie at height ``z`` (u), or, with ``z=None``, all at one
    height (the trail is drawn just under the map plane); else a ValueError.
    """
    pts = np.asarray(flat, dtype=float).reshape(-1, dim)
    if dim == 3 and pts.size:
        height = pts[0, 2] if z is None else z
        if np.any(pts[:, 2] != height):
            raise ValueError(f"{entity_path(entity)}: points off the flat map (z != {height:g})")
    return pts[:, :2]


def _last(batch: pa.RecordBatch, name: str) -> Any:
    """The last row's value of column ``name`` (a list of instances), or None."""
    values = batch.column(batch.schema.names.index(name)).to_pylist()
    return values[-1] if values else None


def _in_file_order(path: pathlib.Path, stores: list[Any]) -> list[Any]:
    """``stores`` in the order they begin in the file. ``RrdReader`` lists them in no file order;
    a store's id is written (as text) in its first message, so the offset where the id first
    appears orders them."""
    if len(stores) < 2:
        return stores
    with open(path, "rb") as f, mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as data:
        first = {s.recording_id: data.find(s.recording_id.encode()) for s in stores}
    return sorted(stores, key=lambda s: (first[s.recording_id] < 0, first[s.recording_id]))


def _blueprint_views(
    reader: RrdReader, path: pathlib.Path
) -> tuple[tuple[tuple[str, str, str], ...], Mapping[str, Mapping[str, Any]]]:
    """The last blueprint's views as (kind, name, origin), and each view's settings by name:
    ``{"ScalarAxis:range": [[lo, hi]], ...}``. The last one sent is the one the viewer shows (a
    run's recording sends one when it starts and one fitted to the run when it ends)."""
    blueprints = _in_file_order(path, reader.blueprints())
    if not blueprints:
        return (), MappingProxyType({})
    heads: dict[str, dict[str, Any]] = {}
    settings: dict[str, dict[str, Any]] = {}
    for chunk in reader.stream(store=blueprints[-1]):
        ent = str(chunk.entity_path).strip("/")
        parts = ent.split("/")
        if len(parts) < 2 or parts[0] != "view":
            continue
        batch = chunk.to_record_batch()
        cols = {n: _last(batch, n) for n in batch.schema.names if ":" in n}
        view_id = parts[1]
        if len(parts) == 2:
            heads.setdefault(view_id, {}).update(cols)
        else:
            settings.setdefault(view_id, {}).update(cols)

    def first(cols: dict[str, Any], name: str) -> str:
        value = cols.get(name)
        return str(value[0]) if value else ""

    views, by_name = [], {}
    for view_id, cols in heads.items():
        name = first(cols, "ViewBlueprint:display_name")
        views.append((first(cols, "ViewBlueprint:class_identifier"), name, first(cols, "ViewBlueprint:space_origin")))
        by_name[name] = MappingProxyType(dict(settings.get(view_id, {})))
    return tuple(sorted(views)), MappingProxyType(by_name)


def read_recording(path: str | os.PathLike) -> RecordingSummary:
    """Read an ``.rrd`` file's first recording store into a :class:`RecordingSummary`."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such recording")
    reader = RrdReader(path)
    views, view_settings = _blueprint_views(reader, path)
    stores = reader.recordings()
    if not stores:
        raise ValueError(f"{path}: no recording store")
    batches: dict[str, list[pa.RecordBatch]] = {}
    components: dict[str, set[str]] = {}
    rows: dict[str, int] = {}
    times: dict[str, set[int]] = {}
    static: set[str] = set()
    order: list[tuple[str, bool]] = []
    for chunk in reader.stream(store=stores[0]):
        ent = entity_path(chunk.entity_path)
        order.append((ent, bool(chunk.is_static)))
        batch = chunk.to_record_batch()
        batches.setdefault(ent, []).append(batch)
        comp = components.setdefault(ent, set())
        for f in batch.schema:
            md = f.metadata or {}
            if md.get(b"rerun:kind") == b"data":
                comp.add(f.name)
        rows.setdefault(ent, 0)
        times.setdefault(ent, set())
        if chunk.is_static:
            static.add(ent)
        elif SIM_TIMELINE in batch.schema.names:
            rows[ent] += batch.num_rows
            tcol = batch.column(batch.schema.names.index(SIM_TIMELINE)).cast(pa.int64())
            times[ent].update(tcol.to_numpy(zero_copy_only=False).tolist())
    return RecordingSummary(
        path=path,
        views=views,
        view_settings=view_settings,
        chunk_order=tuple(order),
        application_id=stores[0].application_id,
        recording_id=stores[0].recording_id,
        blueprints=len(reader.blueprints()),
        entities=tuple(sorted(batches)),
        components=MappingProxyType({e: tuple(sorted(c)) for e, c in components.items()}),
        rows=MappingProxyType(rows),
        time_points=MappingProxyType({e: len(s) for e, s in times.items()}),
        static_entities=frozenset(static),
        _batches=MappingProxyType({e: tuple(b) for e, b in batches.items()}),
    )
