"""``Controller.step_many`` on inputs of any layout and size, and the arrays of its ``FieldBatch``.

The binding reads a C-contiguous float64 column as one slice and copies anything else once; the
results must not depend on which path a column took. The batch's float columns are views of one
buffer, made at their first access: each must be the same read-only array at every access, and
one batch must not share memory with another.
"""

from __future__ import annotations

import numpy as np
import pytest

import pathfollow as pf
from baseline.controller import Helix
from baseline.trajectory import ALPHA, BETA, SPEED, trajectory

FLOAT_COLUMNS = ["time", "s", "d_y", "theta_de", "d_z", "theta_ie", "omega_y", "omega_z", "speed", "period",
                 "vector", "desired_axis", "angular_velocity"]
VECTOR_COLUMNS = {"vector", "desired_axis", "angular_velocity"}


def controller() -> pf.Controller:
    return pf.Controller(pf.Helix(0.01, 0.015, 3), pf.Gains.paper_helix(), speed=SPEED, alpha=ALPHA, beta=BETA)


def columns(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    raw = trajectory(Helix(0.01, 0.015, 3), n)
    return (np.array([p for p, _, _ in raw]), np.array([a for _, a, _ in raw]), np.array([t for _, _, t in raw]))


def assert_same_batch(a: pf.FieldBatch, b: pf.FieldBatch) -> None:
    """Bit for bit (NaN where NaN), every column."""
    assert len(a) == len(b)
    for name in FLOAT_COLUMNS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name, strict=True)
    np.testing.assert_array_equal(a.status_code, b.status_code, strict=True)
    np.testing.assert_array_equal(a.status, b.status, strict=True)


def strided(array: np.ndarray) -> np.ndarray:
    """The same values in a non-contiguous view (every other row of a twice longer array)."""
    spread = np.full((2 * array.shape[0], *array.shape[1:]), np.nan)
    spread[::2] = array
    view = spread[::2]
    assert not view.flags.c_contiguous or view.shape[0] <= 1
    return view


@pytest.mark.parametrize(
    "layout",
    ["fortran", "strided", "float32", "int", "lists", "readonly", "column_of_a_2d_array"],
)
def test_any_layout_gives_the_contiguous_float64_result(layout: str) -> None:
    """Fortran order, strided views, float32 and integer arrays, lists of lists and read-only
    arrays give exactly the result of the C-contiguous float64 columns of the same numbers."""
    positions, axes, times = columns(120)
    if layout == "float32":
        given = [c.astype(np.float32) for c in (positions, axes, times)]
        positions, axes, times = (c.astype(np.float64) for c in given)
    elif layout == "int":  # millimetres and milliseconds as integers: far from the path
        given = [np.round(c * 1000).astype(np.int64) for c in (positions, axes, times)]
        positions, axes, times = (c.astype(np.float64) for c in given)
    elif layout == "fortran":
        given = [np.asfortranarray(positions), np.asfortranarray(axes), times]
        assert not given[0].flags.c_contiguous
    elif layout == "strided":
        given = [strided(positions), strided(axes), strided(times)]
    elif layout == "lists":
        given = [positions.tolist(), axes.tolist(), times.tolist()]
    elif layout == "readonly":
        given = [c.copy() for c in (positions, axes, times)]
        for c in given:
            c.flags.writeable = False
    else:  # the columns sliced out of one (N, 7) array: non-contiguous rows and column
        table = np.hstack([positions, axes, times[:, None]])
        given = [table[:, 0:3], table[:, 3:6], table[:, 6]]
        assert not given[0].flags.c_contiguous and not given[2].flags.c_contiguous
    reference = controller().step_many(positions, axes, times, errors="record")
    batch = controller().step_many(*given, errors="record")
    assert_same_batch(batch, reference)
    if layout != "int":
        assert set(batch.status_code) <= {0, 1}


def test_a_nan_in_a_strided_column_is_caught_at_its_row() -> None:
    """The copied (non-contiguous) path still reaches the core's checks row by row."""
    positions, axes, times = columns(30)
    view = strided(axes)
    view[11, 1] = np.nan
    c = controller()
    with pytest.raises(pf.InputError) as raised:
        c.step_many(positions, view, times)
    assert raised.value.index == 11  # type: ignore[attr-defined]
    assert c.time == times[10]
    recorded = controller().step_many(positions, view, times, errors="record")
    assert recorded.status[11] == "failed" and np.isnan(recorded.theta_de[11])
    assert recorded.status[12] == "tracking"


@pytest.mark.parametrize("n", [1, 2, 3, 100])
def test_small_batches_equal_the_single_steps(n: int) -> None:
    """A few poses (the per-call costs are most of the call) give the loop of `step`."""
    positions, axes, times = columns(n)
    batch = controller().step_many(positions, axes, times)
    single = controller()
    assert len(batch) == n and batch.vector.shape == (n, 3) and batch.status.shape == (n,)
    for k in range(n):
        f = single.step(pf.Pose(positions[k], axes[k], times[k]))
        assert f.error is not None
        assert (batch.s[k], batch.d_y[k], batch.theta_de[k], batch.d_z[k], batch.theta_ie[k]) == f.error.as_tuple()
        np.testing.assert_array_equal(batch.vector[k], f.vector)
        np.testing.assert_array_equal(batch.angular_velocity[k], f.angular_velocity)
        assert (batch.time[k], batch.speed[k], batch.period[k], batch.status[k]) == (f.time, f.speed, f.period, f.status)


def test_every_column_is_the_same_read_only_array_at_every_access() -> None:
    """Each column (and `status`, built at its first access) is one C-contiguous read-only
    array, handed out again at every access and by `as_dict()`; numbers cannot be made
    writeable again."""
    positions, axes, times = columns(40)
    batch = controller().step_many(positions, axes, times)
    flat = batch.as_dict()  # `as_dict()` first: it makes the columns the attributes give
    assert flat["status"] is batch.status is batch.status
    assert flat["status_code"] is batch.status_code
    assert not batch.status.flags.writeable and batch.status.dtype.kind == "U"
    for name in FLOAT_COLUMNS:
        column = getattr(batch, name)
        assert column is getattr(batch, name), name
        assert column.dtype == np.float64 and column.flags.c_contiguous, name
        assert column.shape == ((40, 3) if name in VECTOR_COLUMNS else (40,)), name
        if name not in VECTOR_COLUMNS:
            assert flat[name] is column, name
        assert not column.flags.writeable, name
        with pytest.raises(ValueError):
            column.flags.writeable = True
        with pytest.raises(ValueError):
            column[0] = 0.0
    with pytest.raises(ValueError):
        batch.status_code.flags.writeable = True
    with pytest.raises(ValueError):
        flat["field_x"][0] = 0.0
    assert list(flat) == [*FLOAT_COLUMNS[:10],
                          *(f"{p}_{a}" for p in ("field", "desired_axis", "angular_velocity") for a in "xyz"),
                          "status", "status_code"]


def test_batches_do_not_share_memory() -> None:
    """A batch's columns keep their values while later batches are made (and freed)."""
    positions, axes, times = columns(200)
    first = controller().step_many(positions, axes, times)
    kept = {name: np.array(getattr(first, name)) for name in FLOAT_COLUMNS}
    for _ in range(3):
        other = controller().step_many(positions[:150] + 1e-4, axes[:150], times[:150])
        assert not np.shares_memory(other.s, first.s)
        del other
    for name in FLOAT_COLUMNS:
        np.testing.assert_array_equal(getattr(first, name), kept[name], err_msg=name)
    columns_of_first = [getattr(first, name) for name in FLOAT_COLUMNS]
    del first  # the views keep their buffer alive
    for name, column in zip(FLOAT_COLUMNS, columns_of_first):
        np.testing.assert_array_equal(column, kept[name], err_msg=name)


def test_an_empty_batch_has_empty_columns() -> None:
    batch = controller().step_many(np.empty((0, 3)), np.empty((0, 3)), np.empty(0))
    assert len(batch) == 0 and repr(batch) == "FieldBatch(0 poses)"
    for name in FLOAT_COLUMNS:
        assert getattr(batch, name).shape == ((0, 3) if name in VECTOR_COLUMNS else (0,)), name
    assert batch.status.shape == (0,) and batch.status_code.shape == (0,)
    assert all(column.shape == (0,) for column in batch.as_dict().values())
