"""The lab loop on an N-coil rig (the eight-coil preset) from Python: the coil thread
allocates the field over the rig's channels at every tick and hands a Python driver one current
per channel, each within its channel's limit; the rig's field of them is the commanded one;
with a failed channel the run still completes."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

import pathfollow as pf
import pathfollow.lab as lab
import pathfollow.log
from pathfollow.errors import InputError


class Amplifiers:
    """A Python coil driver of the virtual lab's rig, recording what it is handed."""

    def __init__(self, virtual: lab.VirtualLab) -> None:
        self.virtual = virtual
        self.currents: list[np.ndarray] = []
        self.zeroed = 0

    @property
    def system(self) -> pf.CoilSystem:
        return self.virtual.system

    def apply(self, currents: np.ndarray) -> None:
        self.currents.append(np.array(currents, dtype=float))
        self.virtual.apply(currents)

    def zero(self) -> None:
        self.zeroed += 1
        self.virtual.zero()


def _rig_experiment(coils: pf.CoilSystem) -> pf.Experiment:
    return pf.experiments.helix().replace(coils=coils)


@pytest.mark.parametrize("failed", [None, 2])
def test_run_on_the_eight_coil_rig_hands_the_driver_eight_currents_within_limits(
        tmp_path: Path, failed: int | None) -> None:
    system = pf.CoilSystem.eight_coil()
    if failed is not None:
        system = system.with_channel_limit(failed, 0.0)
    virtual = lab.VirtualLab(_rig_experiment(system))
    assert virtual.channels == 8 and virtual.system == system
    amplifiers = Amplifiers(virtual)
    controller = lab.controller_for(virtual.experiment)
    report = lab.run(controller, virtual, amplifiers, duration=2.0, log=tmp_path / "rig.mcap")
    assert report.outcome == "duration"
    assert amplifiers.zeroed >= 1
    applied = np.array(amplifiers.currents)
    assert applied.ndim == 2 and applied.shape[1] == 8 and len(applied) > 300
    limits = np.array(system.max_currents)
    assert np.all(np.abs(applied) <= limits * (1 + 1e-12))
    assert np.abs(applied).max() > 0.1
    if failed is not None:
        assert np.all(applied[:, failed] == 0.0)
    assert np.all(virtual.measured_currents() == 0.0)
    # The swimmer moved along the path (the helix advances ~1.3 mm/s on the rig).
    s = controller.arc_length
    assert s is not None and s > 1.5e-3, s
    assert report.timing["max_direction_error"] < 1e-9
    data = pathfollow.log.read(tmp_path / "rig.mcap")
    assert data.message_counts["/sample/channels"] == data.message_counts["/sample"] > 100
    assert data.schemas["/sample/channels"] == "pathfollow.ChannelSample"
    logged = np.column_stack([data["/sample/channels"][f"currents.{k}"] for k in range(8)])
    assert "currents.8" not in data["/sample/channels"]
    assert np.all(np.abs(logged) <= limits * (1 + 1e-12)) and np.abs(logged).max() > 0.1
    # The log ends with the coils' zero (a Python driver is handed the newest currents, so
    # the rows logged at 100 Hz need not be among the calls it saw).
    assert np.all(logged[-1] == 0.0)
    if failed is not None:
        assert np.all(logged[:, failed] == 0.0)
    assert np.all(data["/sample"]["current_x"] == 0.0)


def test_the_rigs_field_of_the_allocated_currents_is_the_commanded_field() -> None:
    """At a fixed measured position: the rig's model (`CoilSystem.field`, evaluated apart from
    the coil loop) of every sample's currents against the command sampled at its time."""
    system = pf.CoilSystem.eight_coil()
    virtual = lab.VirtualLab(_rig_experiment(system))
    controller = lab.controller_for(virtual.experiment)
    pose = None
    while pose is None:
        pose = virtual.read(0.2)
    out = controller.step(pose)
    amplifiers = Amplifiers(virtual)
    loop = pf.lab.CoilLoop(amplifiers, system, 2.6, sample_period=0.0, priority=0,
                           lock_memory=False, spin=0.0, clock_offset=virtual.now())
    assert loop.channels == 8
    position = np.array([1.5e-3, -0.5e-3, 0.8e-3])
    samples: list[dict[str, np.ndarray]] = []
    for _ in range(10):
        loop.pose_arrived()
        loop.command(out, position, pose.time)
        time.sleep(0.02)
        samples.append(loop.drain_samples())
    loop.stop()
    times = np.concatenate([s["time"] for s in samples])
    currents = np.concatenate([s["currents"] for s in samples])
    given_up = np.concatenate([s["given_up"] for s in samples])
    assert currents.shape[1] == 8
    checked = 0
    for t, i, g in zip(times, currents, given_up):
        if not np.any(i) or g.any():
            continue
        commanded = np.asarray(out.sample(float(t)))
        produced = np.asarray(system.field(position, i))
        assert np.linalg.norm(produced - commanded) <= 1e-9 * np.linalg.norm(commanded)
        checked += 1
    assert checked > 50


def test_a_network_sender_cannot_drive_a_rig() -> None:
    sender = lab.UdpCurrentSender("127.0.0.1", 9, pf.CoilSystem())
    with pytest.raises(InputError, match="three Helmholtz pairs"):
        lab.CoilLoop(sender, pf.CoilSystem.eight_coil(), 2.6, priority=0)


def test_the_virtual_lab_of_a_rig_takes_one_current_per_channel() -> None:
    virtual = lab.VirtualLab(_rig_experiment(pf.CoilSystem.eight_coil()))
    with pytest.raises(InputError, match="one per channel"):
        virtual.apply([1.0, 0.0, 0.0])
    virtual.apply(np.full(8, 0.5))
    assert np.allclose(virtual.measured_currents(), 0.5)


def test_channel_currents_round_trip_through_a_log(tmp_path: Path) -> None:
    logger = pf.Logger(tmp_path / "channels.mcap", sample_period=0.0)
    rng = np.random.default_rng(3)
    rows = rng.normal(0.0, 3.0, size=(40, 8))
    for k, row in enumerate(rows):
        assert logger.channel_sample(0.001 * (k + 1), (1e-3, 0.0, 0.0), row,
                                     given_up=(k == 5, False), last=k == len(rows) - 1)
    with pytest.raises(InputError, match="number of channel currents"):
        logger.channel_sample(1.0, (0.0, 0.0, 0.0), np.zeros(3))
    logger.close()
    table = pathfollow.log.read(tmp_path / "channels.mcap")["/sample/channels"]
    back = np.column_stack([table[f"currents.{k}"] for k in range(8)])
    assert np.array_equal(back, rows)
    assert list(np.flatnonzero(table["given_up_magnitude"])) == [5]


@pytest.mark.parametrize("bad", [[], [0.5] * 17, [1.0, float("nan")]])
def test_a_bad_channel_array_is_an_input_error(tmp_path: Path, bad: list[float]) -> None:
    with pf.Logger(tmp_path / "bad.mcap") as logger:
        with pytest.raises(InputError):
            logger.channel_sample(0.001, (0.0, 0.0, 0.0), bad)


def test_the_live_view_streams_a_rigs_channel_currents(tmp_path: Path) -> None:
    pytest.importorskip("foxglove")
    from pathfollow._pathfollow import log_channels

    (info,) = [c for c in log_channels(["/sample/channels"])
               if c["topic"] == "/sample/channels"]
    assert info["schema_name"] == "pathfollow.ChannelSample"
    assert info["message_encoding"] == info["schema_encoding"] == "protobuf"
    view = lab.LiveView(port=0)
    try:
        virtual = lab.VirtualLab(_rig_experiment(pf.CoilSystem.eight_coil()))
        report = lab.run(lab.controller_for(virtual.experiment), virtual, virtual,
                         duration=1.0, log=tmp_path / "live.mcap", live=view)
    finally:
        view.close()
    assert report.outcome == "duration"
    data = pathfollow.log.read(tmp_path / "live.mcap")
    assert view.published["/sample/channels"] == data.message_counts["/sample/channels"] > 50
