"""Field-per-ampere maps: written and read back exactly (CSV, NPZ), the multipole fit of the
eight-coil rig's maps and of a known model's, the MPEM export read back exactly, bad files as
InputErrors naming file and line or array, and every kind of CoilSystem pickled."""

from __future__ import annotations

import copy
import pickle
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pytest

import pathfollow as pf
from pathfollow.coil_maps import read_maps, write_maps
from pathfollow.errors import InputError


def _grid(n: int = 5, half: float = 0.03) -> np.ndarray:
    axis = np.linspace(-half, half, n)
    return np.array([(x, y, z) for x in axis for y in axis for z in axis])


KNOWN = """
System_Name: known
Workspace_Dimensions:
- [-0.03, 0.03]
- [-0.03, 0.03]
- [-0.03, 0.03]
Coil_List: [Coil_1, Coil_2]
Coil_1:
  Source_List: [Src_1, Src_2]
  Src_1:
    A_Coeff: ~
    B_Coeff: [3.0e-6, 2.0e-7, -1.0e-8]
    Source_Position: [0.12, 0.0, 0.01]
    Source_Direction: [-1.0, 0.1, 0.0]
  Src_2:
    A_Coeff: [4.0e-4, -2.0e-3, 5.0e-2]
    B_Coeff: ~
    Source_Position: [0.0, 0.0, 0.0]
    Source_Direction: [0.0, 0.3, 1.0]
Coil_2:
  Source_List: [Src_1]
  Src_1:
    A_Coeff: ~
    B_Coeff: [-2.0e-6, 4.0e-8]
    Source_Position: [0.0, -0.1, 0.08]
    Source_Direction: [0.0, 1.0, -0.8]
"""


@pytest.fixture()
def known(tmp_path: Path) -> pf.CoilSystem:
    pytest.importorskip("yaml")
    path = tmp_path / "known.yaml"
    path.write_text(KNOWN)
    return pf.CoilSystem.from_mpem(path, max_current=[5.0, 6.0], resistance=2.0)


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_the_maps_of_any_coil_system_are_written_and_read_back_exactly(
        tmp_path: Path, suffix: str) -> None:
    rig = pf.CoilSystem.eight_coil()
    points = _grid(3)
    path = tmp_path / f"eight{suffix}"
    rig.to_maps(path, points)
    read_points, field = read_maps(path)
    np.testing.assert_array_equal(read_points, points)
    assert field.shape == (len(points), 8, 3)
    for i in (0, 7, 26):
        np.testing.assert_array_equal(field[i].T, rig.actuation_matrix(points[i])[:3])
    # The pairs too (3 channels).
    pf.CoilSystem().to_maps(tmp_path / f"pairs{suffix}", points[:2])
    assert read_maps(tmp_path / f"pairs{suffix}")[1].shape == (2, 3, 3)


def test_the_eight_coil_rig_is_fitted_from_its_exported_maps(tmp_path: Path) -> None:
    """Export the rig's maps, fit them, compare: the dipole-and-higher-order sources at the
    windings (6 coefficients a coil) within 1e-4 of the RMS field on and between the points,
    held out as well; the harmonic series, which needs no geometry, within 1 %."""
    rig = pf.CoilSystem.eight_coil()
    path = tmp_path / "eight.csv"
    rig.to_maps(path, _grid(7))
    fitted, report = pf.CoilSystem.from_maps(path, sources="dipoles", rig=rig)
    assert fitted.kind == "mpem" and fitted.name == "eight.csv" and fitted.channels == 8
    assert fitted.max_currents == rig.max_currents and fitted.resistances == rig.resistances
    assert report["points"] == 343 and report["folds"] == 5
    assert report["worst_relative_rms"] < 1e-4, report["text"]
    for c in report["channels"]:
        assert c["coefficients"] == 6
        assert c["relative_held_out"] < 3 * c["relative_rms"]
        assert c["max_residual"] >= c["rms_residual"] > 0.0
    assert "held-out" in report["text"]
    for point in ([0.011, -0.017, 0.004], [-0.024, 0.02, 0.027]):
        ours, theirs = fitted.actuation_matrix(point), rig.actuation_matrix(point)
        scale = np.abs(theirs[:3]).max()
        assert np.abs(ours[:3] - theirs[:3]).max() < 1e-4 * scale
        assert np.abs(ours[3:] - theirs[3:]).max() < 2e-3 * np.abs(theirs[3:]).max()
    harmonic, report = pf.CoilSystem.fit_maps(*read_maps(path), order=6)
    assert report["channels"][0]["coefficients"] == 48
    assert report["worst_relative_rms"] < 1e-2, report["text"]
    assert harmonic.max_currents == [8.0] * 8


def test_a_known_model_is_recovered_from_its_maps(known: pf.CoilSystem) -> None:
    points = _grid(5)
    field = np.stack([known.actuation_matrix(p)[:3].T for p in points])
    truth = known.rig_parameters
    sources = [[{"position": s["position"], "direction": s["direction"],
                 "expansion": "interior" if s["a"] else "exterior",
                 "order": max(len(s["a"]), len(s["b"]))} for s in coil] for coil in truth["coils"]]
    fitted, report = pf.CoilSystem.fit_maps(points, field, sources=sources, folds=3,
                                            max_current=[5.0, 6.0], resistance=2.0)
    assert report["worst_relative_rms"] < 1e-11
    for coil, fitted_coil in zip(truth["coils"], fitted.rig_parameters["coils"]):
        for s, f in zip(coil, fitted_coil):
            np.testing.assert_allclose(f["a"] + f["b"], s["a"] + s["b"], rtol=1e-9, atol=0)
    with pytest.raises(InputError, match="field components"):
        pf.CoilSystem.fit_maps(points[:2], field[:2], sources=[[{**sources[0][1], "order": 9}]] * 2,
                               folds=0)
    with pytest.raises(InputError, match="degenerate"):
        pf.CoilSystem.fit_maps(points, field, sources=[[sources[1][0]] * 2] * 2)
    with pytest.raises(InputError, match="rig="):
        pf.CoilSystem.fit_maps(points, field, sources="rig")
    with pytest.raises(InputError, match="expansion"):
        pf.CoilSystem.fit_maps(points, field, sources=[[{**sources[1][0], "expansion": "x"}]] * 2)


def test_to_mpem_is_read_back_exactly(tmp_path: Path, known: pf.CoilSystem) -> None:
    pytest.importorskip("yaml")
    known.to_mpem(tmp_path / "again.yaml")
    again = pf.CoilSystem.from_mpem(tmp_path / "again.yaml", max_current=[5.0, 6.0],
                                    resistance=2.0)
    assert again == known and again.name == "known"
    rig = pf.CoilSystem.eight_coil()
    rig.to_maps(tmp_path / "eight.npz", _grid(4))
    fitted, _ = pf.CoilSystem.from_maps(tmp_path / "eight.npz", sources="rig", rig=rig, order=8)
    fitted.to_mpem(tmp_path / "fitted.yaml")
    back = pf.CoilSystem.from_mpem(tmp_path / "fitted.yaml", max_current=8.0, resistance=2.2)
    assert back == fitted
    np.testing.assert_array_equal(back.actuation_matrix([0.01, 0.0, -0.02]),
                                  fitted.actuation_matrix([0.01, 0.0, -0.02]))
    with pytest.raises(InputError, match="to_mpem writes a multipole model") as refused:
        rig.to_mpem(tmp_path / "rig.yaml")
    assert "fit its maps first" in str(refused.value)


def test_every_coil_system_pickles(known: pf.CoilSystem) -> None:
    systems = [
        pf.CoilSystem(),
        pf.CoilSystem(radius=(0.1, 0.12, 0.14), max_current=8.0, quadrature_nodes=32),
        pf.CoilSystem.eight_coil(),
        pf.CoilSystem.eight_coil().with_channel_limit(3, 0.0),
        known,
        pf.CoilSystem.from_rig_parameters(known.rig_parameters),
    ]
    for system in systems:
        again = pickle.loads(pickle.dumps(system))
        assert again == system and again.kind == system.kind
        assert copy.deepcopy(system) == system
        assert pf.CoilSystem.from_rig_parameters(system.rig_parameters) == system
    assert pickle.loads(pickle.dumps(systems[3])).max_currents[3] == 0.0
    with pytest.raises(InputError, match="kind"):
        pf.CoilSystem.from_rig_parameters({"kind": "magnet"})


CSV_OK = "x,y,z,channel,bx,by,bz\n0,0,0,0,1e-4,0,0\n0,0,0,1,0,1e-4,0\n0.01,0,0,1,0,1e-4,0\n" \
         "0.01,0,0,0,1e-4,0,0\n"


@pytest.mark.parametrize(("edit", "message"), [
    (lambda t: t.replace("x,y,z", "x,y"), "line 1: expected the header"),
    (lambda t: t + "0,0,0\n", "line 6: expected 7 values"),
    (lambda t: t + "0,0,0.02,0,a,0,0\n", "line 6: not a number"),
    (lambda t: t + "0,0,0.02,0,nan,0,0\n", "line 6: a value is NaN"),
    (lambda t: t + "0,0,0,1,0,1e-4,0\n", "line 6: channel 1 at"),
    (lambda t: t + "0,0,0.02,-1,0,1e-4,0\n", "line 6: channel -1 is negative"),
    (lambda t: t + "0,0,0.02,0.5,0,1e-4,0\n", "line 6: channel '0.5'"),
    (lambda t: t + "0,0,0.02,0,0,1e-4,0\n", "no row for channel 1"),
    (lambda t: t.split("\n")[0] + "\n", "no maps"),
])
def test_bad_csv_maps_are_input_errors_naming_the_line(
        tmp_path: Path, edit: Callable[[str], str], message: str) -> None:
    good = tmp_path / "good.csv"
    good.write_text(CSV_OK)
    points, field = read_maps(good)
    assert points.shape == (2, 3) and field.shape == (2, 2, 3) and field[1, 0, 0] == 1e-4
    path = tmp_path / "bad.csv"
    path.write_text(edit(CSV_OK))
    with pytest.raises(InputError, match=message) as info:
        pf.CoilSystem.from_maps(path)
    assert "bad.csv" in str(info.value)


@pytest.mark.parametrize(("arrays", "message"), [
    ({"points": np.zeros((2, 3))}, "array 'field_per_ampere': missing"),
    ({"points": np.zeros((2, 2)), "field_per_ampere": np.zeros((2, 1, 3))}, "array 'points': shape"),
    ({"points": np.zeros((2, 3)), "field_per_ampere": np.zeros((3, 1, 3))}, "does not match"),
    ({"points": np.zeros((2, 3)), "field_per_ampere": np.full((2, 1, 3), np.nan)}, "NaN"),
    ({"points": np.array([["a"] * 3] * 2), "field_per_ampere": np.zeros((2, 1, 3))}, "not numbers"),
])
def test_bad_npz_maps_are_input_errors_naming_the_array(
        tmp_path: Path, arrays: dict[str, np.ndarray], message: str) -> None:
    path = tmp_path / "bad.npz"
    save: Any = np.savez
    save(path, **arrays)
    with pytest.raises(InputError, match=message) as info:
        read_maps(path)
    assert "bad.npz" in str(info.value)


def test_unknown_suffixes_and_shapes_are_input_errors(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="suffix"):
        read_maps(tmp_path / "maps.txt")
    with pytest.raises(InputError, match="suffix"):
        pf.CoilSystem.eight_coil().to_maps(tmp_path / "maps.json", _grid(2))
    with pytest.raises(InputError, match="points"):
        pf.CoilSystem.eight_coil().to_maps(tmp_path / "maps.csv", np.zeros((2, 2)))
    with pytest.raises(InputError, match="P, N, 3"):
        write_maps(tmp_path / "maps.csv", np.zeros((2, 3)), np.zeros((2, 3)))
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(InputError, match="junk.npz"):
        read_maps(tmp_path / "junk.npz")


def test_the_held_out_residual_is_the_prediction_error_of_the_other_folds() -> None:
    """The report's held-out RMS against fits to each fold's complement (folds=0) predicting
    the fold's points through actuation_matrix."""
    rig = pf.CoilSystem.eight_coil()
    points = _grid(5)
    field = np.stack([rig.actuation_matrix(p)[:3].T for p in points])
    _, report = pf.CoilSystem.fit_maps(points, field, order=3, folds=3)
    squared = np.zeros(8)
    for fold in range(3):
        out = np.arange(len(points)) % 3 == fold
        model, _ = pf.CoilSystem.fit_maps(points[~out], field[~out], order=3, folds=0,
                                          centre=np.zeros(3))
        for p, b in zip(points[out], field[out]):
            squared += np.sum((model.actuation_matrix(p)[:3].T - b) ** 2, axis=1)
    held_out = np.sqrt(squared / len(points))
    for k, c in enumerate(report["channels"]):
        assert c["held_out_rms"] == pytest.approx(held_out[k], rel=1e-9)
        assert c["held_out_rms"] > c["rms_residual"]


def test_the_guides_maps_example_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The maps example of docs/guide/lab-runtime.md, on the eight-coil rig's exported maps."""
    import re

    pytest.importorskip("yaml")
    guide = (Path(__file__).resolve().parents[1] / "docs" / "guide" / "lab-runtime.md").read_text()
    (block,) = re.findall(r"```py\n(.*?)```", guide, flags=re.S)
    monkeypatch.chdir(tmp_path)
    pf.CoilSystem.eight_coil().to_maps("maps.csv", _grid(5))
    namespace: dict[str, object] = {"pf": pf, "print": lambda *_: None}
    exec(compile(block, "docs/guide/lab-runtime.md", "exec"), namespace)
    rig = namespace["rig"]
    assert isinstance(rig, pf.CoilSystem) and rig.channels == 8
    assert pf.CoilSystem.from_mpem("rig.yaml") == rig
