"""Every value type pickles and comes back equal (issue 10, defect 8), so that experiments,
their parts and their results can be sent to a process pool."""

from __future__ import annotations

import concurrent.futures
import copy
import pickle
from typing import Any

import numpy as np
import pytest

import pathfollow as pf
from pathfollow import errors

AXIS = (0.3, -0.2, 0.93)  # not unit: the constructor normalises it


def values() -> list[Any]:
    rng = np.random.default_rng(7)
    # Non-planar waypoints (a twisted curve): the spline's plane fit and projection are not
    # applied, planar ones (the last) are projected: both must come back bit for bit.
    t = np.linspace(0.0, 2.0, 9)
    twisted = np.c_[np.cos(t), np.sin(t), 0.3 * t**2] * 1e-2 + rng.normal(0, 1e-5, (9, 3))
    planar = np.c_[t, np.sin(t), 0.0 * t] * 1e-2
    return [
        pf.Helix(0.01, 0.015, 2.0, origin=(1e-3, 0.0, 2e-3), axis=AXIS),
        pf.Helix(0.01, -0.015, 0.5),
        pf.InclinedSinusoid(2.5e-3, 0.03, 1.5, 0.25, origin=(0.0, 1e-3, 0.0), heading=0.4),
        pf.Line((0.0, 0.0, 0.0), (0.01, 0.002, -0.003)),
        pf.Spline(twisted),
        pf.Spline(planar),
        pf.Gains(5e4, 4.0, 9e4, 300.0),
        pf.Gains.paper_sinusoid(),
        pf.Pose((1e-3, 2e-3, 3e-3), AXIS, 0.5),
        pf.Pose((1e-3, 2e-3, 3e-3), AXIS, 0.5, velocity=(1e-4, 0.0, -1e-5)),
        pf.ErrorState(0.01, 1e-4, 0.2, -3e-4, -0.1),
        pf.Swimmer(),
        pf.Swimmer(helix_radius=0.5e-3, handedness="left", head=False, temperature=293.0,
                   drift_velocity=(1e-5, 0.0, 0.0), wall={"radius": 0.03, "floor": False},
                   reference_field=2e-3),
        pf.CoilSystem(),
        pf.CoilSystem(radius=(0.1, 0.12, 0.14), max_current=8.0, quadrature_nodes=32),
        pf.StereoCamera(),
        pf.StereoCamera(rate=30.0, latency=0.02, seed=2**64 - 1),
        pf.experiments.helix(),
        pf.experiments.inclined_sinusoid(),
        pf.experiments.helix().replace(
            path=pf.Helix(0.008, 0.012, 1.5, axis=AXIS), gains=pf.Gains.paper_sinusoid(),
            swimmer=pf.Swimmer(temperature=293.0), coils=pf.CoilSystem(max_voltage=40.0),
            camera=pf.StereoCamera(rate=20.0), seed=12,
            controller={"frequency": 2.0, "recovery": True, "speed": None}, duration=5.0,
        ),
        pf.experiments.inclined_sinusoid().replace(path=pf.Spline(twisted), duration=1.0),
        pf.Controller.default_settings(),
    ]


@pytest.mark.parametrize("protocol", [2, pickle.HIGHEST_PROTOCOL])
def test_values_round_trip_equal(protocol: int) -> None:
    for value in values():
        copied = pickle.loads(pickle.dumps(value, protocol=protocol))
        assert type(copied) is type(value)
        assert copied == value, value
        assert repr(copied) == repr(value)
        if isinstance(value, pf.Experiment):  # not compared by `==`
            assert copied.paper == value.paper and copied.name == value.name
    assert copy.deepcopy(values()[0]) == values()[0]


def test_equality_is_by_value() -> None:
    """The round trip test could pass with an `__eq__` that is always true."""
    helix, other_helix = pf.Helix(0.01, 0.015, 2.0), pf.Helix(0.01, 0.015, 2.0 + 1e-15)
    assert helix == pf.Helix(0.01, 0.015, 2.0) and helix != other_helix
    assert helix != pf.Line((0, 0, 0), (1, 0, 0)) and helix != "helix"
    assert pf.Swimmer() != pf.Swimmer(turns=4.0)
    assert pf.CoilSystem() != pf.CoilSystem(max_current=8.0)
    assert pf.StereoCamera() != pf.StereoCamera(seed=1)
    helix_experiment = pf.experiments.helix()
    assert helix_experiment != helix_experiment.replace(seed=1)
    assert helix_experiment != pf.experiments.inclined_sinusoid()
    assert helix_experiment.replace(seed=1) == helix_experiment.replace(seed=1)


def test_rebuilt_paths_compute_the_same() -> None:
    for path in values()[:6]:
        assert isinstance(path, pf.Path)
        copied = pickle.loads(pickle.dumps(path))
        s = np.linspace(0.0, path.length, 17)
        assert np.array_equal(copied.sample(s), path.sample(s))


def test_results_round_trip_equal() -> None:
    result = pf.simulate(pf.experiments.helix().replace(duration=1.5))
    copied = pickle.loads(pickle.dumps(result))
    assert copied == result
    assert repr(copied) == repr(result)
    assert copied.paper == result.paper and copied.name == result.name
    assert copied.outcome == result.outcome and copied.outcome_text() == result.outcome_text()
    assert copied.summary == result.summary
    assert str(copied.table()) == str(result.table())
    assert np.array_equal(copied.reference, result.reference)
    for name, column in result.control.items():
        np.testing.assert_array_equal(copied.control[name], column, err_msg=name)
    assert copied.physics.keys() == result.physics.keys()
    other = pf.simulate(pf.experiments.helix().replace(duration=1.5, seed=1))
    assert other != result


def run_in_worker(experiment: pf.Experiment) -> pf.SimResult:
    return pf.simulate(experiment)


def test_a_process_pool_runs_experiments() -> None:
    experiments = [pf.experiments.helix().replace(duration=0.5, seed=k) for k in range(2)]
    with concurrent.futures.ProcessPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(run_in_worker, experiments))
    assert results == [pf.simulate(e) for e in experiments]


def test_errors_round_trip_with_their_data() -> None:
    caught: list[BaseException] = []
    for make in [
        lambda: pf.Helix(-1.0, 0.01, 1.0),
        lambda: pf.Helix(0.01, 0.015, 1.0).frame(1.0),
        lambda: pf.Helix(0.01, 0.0, 0.5).project((0.0, 0.0, 0.0)),
        lambda: pf.Line((0, 0, 0), (1, 0, 0)).project((2.0, 0.0, 0.0)),
        lambda: pf.log.read("/nonexistent/run.mcap"),
    ]:
        with pytest.raises(errors.PathFollowError) as info:
            make()
        caught.append(info.value)
    assert {type(e) for e in caught} >= {errors.InputError, errors.DomainError,
                                          errors.PathEndError, errors.LogError}
    for error in caught:
        copied = pickle.loads(pickle.dumps(error))
        assert type(copied) is type(error) and copied.args == error.args
        assert vars(copied) == vars(error)
        assert vars(error) or isinstance(error, errors.LogError), error  # the data attributes


def test_a_new_controller_pickles_and_a_used_one_says_why_not() -> None:
    experiment = pf.experiments.helix()
    controller = pf.Controller(experiment.path, experiment.gains, speed=1e-3, recovery=True,
                               field_mode="slewing_axis")
    copied = pickle.loads(pickle.dumps(controller))
    assert copied.path == controller.path and copied.gains == controller.gains
    assert copied.settings == controller.settings
    frame = experiment.path.frame(1e-3)
    pose = pf.Pose(frame.position, frame.tangent, 0.0)
    assert repr(copied.step(pose)) == repr(controller.step(pose))
    with pytest.raises(TypeError, match="seen poses"):
        pickle.dumps(controller)
    controller.reset()
    assert pickle.loads(pickle.dumps(controller)).settings == controller.settings
