"""Field-per-ampere maps of a coil rig on files: what a gaussmeter sweep measures (one coil
driven at a time) or another model exports, for ``CoilSystem.from_maps`` (the fit of a
multipole model, in the core) and ``CoilSystem.to_maps``.

Two formats, chosen by the file's suffix:

- **CSV** (``.csv``): a header line ``x,y,z,channel,bx,by,bz``, then one row per point and
  channel: the point (m), the channel's index (0, 1, ..., N-1) and its field per ampere (T/A)
  there. Every point has a row for every channel, once; a point's rows need not be adjacent (a
  point is its exact x, y, z). Lines starting with ``#`` and blank lines are skipped.
- **NPZ** (``.npz``, ``numpy.savez``): ``points``, shape (P, 3), in m, and
  ``field_per_ampere``, shape (P, N, 3), in T/A: channel ``k``'s field at point ``i`` is
  ``field_per_ampere[i, k]``.

Written floats are exact (``repr``), so a file written and read back gives the same arrays.
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np
import numpy.typing as npt

from .errors import InputError

__all__ = ["CSV_HEADER", "read_maps", "write_maps"]

CSV_HEADER = "x,y,z,channel,bx,by,bz"
"""The CSV maps' header line: the point (m), the channel, its field per ampere (T/A)."""


def _fail(path: str | os.PathLike[str], where: str, message: str) -> InputError:
    error = InputError(f"field maps {os.fspath(path)!s}: {where}: {message}")
    error.quantity = "field maps"
    return error


def _kind(path: str | os.PathLike[str]) -> str:
    suffix = os.path.splitext(os.fspath(path))[1].lower()
    if suffix not in (".csv", ".npz"):
        raise _fail(path, "name", f"unknown suffix {suffix!r} (.csv or .npz)")
    return suffix[1:]


def _read_csv(path: str | os.PathLike[str]) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    rows: dict[tuple[float, float, float], dict[int, tuple[float, float, float]]] = {}
    header_seen = False
    with open(path, encoding="utf-8") as f:
        for number, line in enumerate(f, start=1):
            text = line.strip()
            if not text or text.startswith("#"):
                continue
            where = f"line {number}"
            if not header_seen:
                if text.replace(" ", "") != CSV_HEADER:
                    raise _fail(path, where, f"expected the header {CSV_HEADER!r}, got {text!r}")
                header_seen = True
                continue
            cells = [c.strip() for c in text.split(",")]
            if len(cells) != 7:
                raise _fail(path, where, f"expected 7 values ({CSV_HEADER}), got {len(cells)}")
            try:
                x, y, z = (float(c) for c in cells[:3])
                b = (float(cells[4]), float(cells[5]), float(cells[6]))
            except ValueError as e:
                raise _fail(path, where, f"not a number: {e}") from None
            if not all(math.isfinite(v) for v in (x, y, z, *b)):
                raise _fail(path, where, "a value is NaN or infinite")
            try:
                channel = int(cells[3])
            except ValueError:
                raise _fail(path, where, f"channel {cells[3]!r} is not an integer") from None
            if channel < 0:
                raise _fail(path, where, f"channel {channel} is negative")
            point = rows.setdefault((x, y, z), {})
            if channel in point:
                raise _fail(path, where, f"channel {channel} at ({x}, {y}, {z}) m repeats")
            point[channel] = b
    if not header_seen:
        raise _fail(path, "line 1", f"no header {CSV_HEADER!r}")
    if not rows:
        raise _fail(path, "rows", "no maps")
    channels = max(max(point) for point in rows.values()) + 1
    field = np.empty((len(rows), channels, 3))
    for i, (p, point) in enumerate(rows.items()):
        missing = sorted(set(range(channels)) - set(point))
        if missing:
            raise _fail(path, "rows", f"the point ({p[0]}, {p[1]}, {p[2]}) m has no row for "
                        f"channel {missing[0]} (every point needs all {channels} channels)")
        for k, b in point.items():
            field[i, k] = b
    return np.array(list(rows), dtype=np.float64), field


def _read_npz(path: str | os.PathLike[str]) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    try:
        archive = np.load(path, allow_pickle=False)
    except (ValueError, OSError) as e:
        if isinstance(e, FileNotFoundError):
            raise
        raise _fail(path, "file", f"not a readable .npz archive ({e})") from None
    with archive:
        arrays: dict[str, npt.NDArray[np.float64]] = {}
        for name, ndim in (("points", 2), ("field_per_ampere", 3)):
            if name not in archive.files:
                raise _fail(path, f"array {name!r}", f"missing (the archive has {archive.files})")
            value: npt.NDArray[Any] = archive[name]
            if not (np.issubdtype(value.dtype, np.floating) or np.issubdtype(value.dtype, np.integer)):
                raise _fail(path, f"array {name!r}", f"not numbers (dtype {value.dtype})")
            if value.ndim != ndim or value.shape[-1] != 3:
                shape = "(P, 3)" if ndim == 2 else "(P, N, 3)"
                raise _fail(path, f"array {name!r}", f"shape {value.shape}, expected {shape}")
            value = value.astype(np.float64)
            if not np.all(np.isfinite(value)):
                raise _fail(path, f"array {name!r}", "a value is NaN or infinite")
            arrays[name] = value
    points, field = arrays["points"], arrays["field_per_ampere"]
    if field.shape[0] != points.shape[0] or field.shape[1] == 0:
        raise _fail(path, "array 'field_per_ampere'",
                    f"shape {field.shape} does not match points {points.shape} (P, N >= 1, 3)")
    return points, field


def read_maps(path: str | os.PathLike[str]) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """The maps at ``path`` (``.csv`` or ``.npz``, the module's formats): ``points`` (m,
    shape (P, 3)) and ``field_per_ampere`` (T/A, shape (P, N, 3)). Raises ``InputError``
    naming the file and the line or array of a file that does not follow the format, and
    ``OSError`` when it cannot be read."""
    if _kind(path) == "csv":
        return _read_csv(path)
    return _read_npz(path)


def write_maps(path: str | os.PathLike[str], points: npt.ArrayLike,
               field_per_ampere: npt.ArrayLike) -> None:
    """Writes ``points`` (m, (P, 3)) and ``field_per_ampere`` (T/A, (P, N, 3)) to ``path`` in
    the format of its suffix; ``read_maps`` gives the same arrays back."""
    kind = _kind(path)
    p = np.asarray(points, dtype=np.float64)
    b = np.asarray(field_per_ampere, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or b.ndim != 3 or b.shape[2] != 3 or b.shape[0] != p.shape[0]:
        error = InputError(f"maps need points (P, 3) and field_per_ampere (P, N, 3), got {p.shape} "
                           f"and {b.shape}")
        error.quantity = "field maps"
        raise error
    if kind == "npz":
        with open(path, "wb") as f:
            np.savez(f, points=p, field_per_ampere=b)
        return
    with open(path, "w", encoding="utf-8") as f:
        f.write("# pathfollow field-per-ampere maps: point (m), channel, field per ampere (T/A)\n")
        f.write(CSV_HEADER + "\n")
        for i in range(p.shape[0]):
            x, y, z = (repr(float(v)) for v in p[i])
            for k in range(b.shape[1]):
                bx, by, bz = (repr(float(v)) for v in b[i, k])
                f.write(f"{x},{y},{z},{k},{bx},{by},{bz}\n")
