"""The viewers' outputs of a short simulated run: the Rerun recording (read back with Rerun's
own `rerun.chunk.RrdReader`, and checked against the log read by the official `mcap` decoder),
its blueprint, the Foxglove layout (every topic and message path it names exists in the log),
the scene colours shared with the MCAP log, the replay command, and a damaged log."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import warnings
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

import pathfollow as pf
from pathfollow import viewers
from pathfollow.cli import main
from pathfollow.errors import LogWarning

DURATION = 6.0  # s: 150 control steps, 600 logged samples, 12 travelled-path messages


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    folder = tmp_path_factory.mktemp("viewers")
    log = folder / "run.mcap"
    pf.simulate("helix", duration=DURATION, log=log, progress=False)
    rrd = folder / "run.rrd"
    assert viewers.to_rerun(log, rrd) is None
    return log, rrd


def official(log: Path) -> dict[str, list[tuple[int, Any]]]:
    """Every message by topic, decoded by the official reader: (log time ns, protobuf)."""
    out: dict[str, list[tuple[int, Any]]] = defaultdict(list)
    with open(log, "rb") as f:
        for _, channel, message, proto in make_reader(
            f, decoder_factories=[DecoderFactory()]
        ).iter_decoded_messages():
            out[channel.topic].append((message.log_time, proto))
    return out


def columns(rrd: Path) -> dict[str, dict[str, list[Any]]]:
    """Every column of every entity of a recording: entity -> column -> values in row order
    (static and temporal rows each in their own chunks)."""
    import rerun.chunk

    out: dict[str, dict[str, list[Any]]] = defaultdict(lambda: defaultdict(list))
    for chunk in rerun.chunk.RrdReader(rrd).store().stream().to_chunks():
        batch = chunk.to_record_batch()
        for name in batch.schema.names:
            out[chunk.entity_path][name] += batch.column(name).to_pylist()
    return out


def test_the_recording_holds_the_experiment(run: tuple[Path, Path]) -> None:
    log, rrd = run
    messages = official(log)
    data = columns(rrd)
    entities = set(data)
    for entity in [viewers.REFERENCE, viewers.MEASURED_PATH, viewers.TRUE_PATH,
                   f"{viewers.SWIMMER}/tail", f"{viewers.SWIMMER}/head", viewers.SWIMMER,
                   viewers.TRUE_SWIMMER, viewers.DESIRED_AXIS, viewers.FIELD_ARROW, viewers.COILS,
                   viewers.DISTANCE_ERRORS, viewers.ANGLE_ERRORS, viewers.FIELD_PLOT,
                   viewers.CURRENTS_PLOT, viewers.STATUS, viewers.DESCRIPTION]:
        assert f"/{entity}" in entities, entity

    # The reference: the logged points (float32 in Rerun: 1 nm on 15 mm), all on the helix of
    # radius 10 mm about the z axis.
    reference = np.array(data[f"/{viewers.REFERENCE}"]["LineStrips3D:strips"][0][0])
    logged = messages["/scene/reference_path"][0][1].entities[0].lines[0].points
    np.testing.assert_allclose(reference, [[p.x, p.y, p.z] for p in logged], atol=2e-9, rtol=0)
    np.testing.assert_allclose(np.hypot(reference[:, 0], reference[:, 1]), 0.01, atol=2e-9)

    # The measured path: one segment per step after the first, from each measured position to
    # the next, at the step's time on the duration timeline (seconds of experiment time).
    control = [(t, m) for t, m in messages["/control"]]
    measured = np.array([[m.measured.position.x, m.measured.position.y, m.measured.position.z]
                         for _, m in control])
    path = data[f"/{viewers.MEASURED_PATH}"]
    segments = np.array([s[0] for s in path["LineStrips3D:strips"] if s])
    assert segments.shape == (len(control) - 1, 2, 3)
    np.testing.assert_allclose(segments[:, 0], measured[:-1], atol=2e-9, rtol=0)
    np.testing.assert_allclose(segments[:, 1], measured[1:], atol=2e-9, rtol=0)
    times = np.array([np.timedelta64(t, "ns").astype(np.int64) for t in path["time"]
                      if t is not None])
    assert times.tolist() == [t for t, _ in control[1:]]

    # The errors, in um and rad, at the control steps' times.
    distance = data[f"/{viewers.DISTANCE_ERRORS}"]
    scalars = np.array([v for v in distance["Scalars:scalars"] if v])
    expected = np.array([[m.error.d_y, m.error.d_z] for _, m in control]) * 1e6
    np.testing.assert_allclose(scalars, expected, rtol=1e-12)
    assert distance["SeriesLines:names"][0] == ["d_y (um)", "d_z (um)"]

    # The field (mT) and the currents (A) of every logged sample.
    samples = messages["/sample"]
    field = np.array([v for v in data[f"/{viewers.FIELD_PLOT}"]["Scalars:scalars"] if v])
    np.testing.assert_allclose(field, [[s.field.x * 1e3, s.field.y * 1e3, s.field.z * 1e3]
                                       for _, s in samples], rtol=1e-12)
    currents = np.array([v for v in data[f"/{viewers.CURRENTS_PLOT}"]["Scalars:scalars"] if v])
    np.testing.assert_allclose(currents, [[s.currents.x, s.currents.y, s.currents.z]
                                          for _, s in samples], rtol=1e-12)

    # The swimmer's pose: the measured translation, and the rotation takes the body x onto
    # the measured axis.
    swimmer = data[f"/{viewers.SWIMMER}"]
    translation = np.array([v[0] for v in swimmer["Transform3D:translation"] if v])
    np.testing.assert_allclose(translation, measured, atol=2e-9, rtol=0)
    quaternion = np.array([v[0] for v in swimmer["Transform3D:quaternion"] if v])
    x, y, z, w = quaternion.T
    rotated = np.column_stack([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)])
    axis = np.array([[m.measured.axis.x, m.measured.axis.y, m.measured.axis.z] for _, m in control])
    np.testing.assert_allclose(rotated, axis / np.linalg.norm(axis, axis=1)[:, None], atol=1e-6)

    # The status lane names the logged codes with the log's names.
    states = [s for s in data[f"/{viewers.STATUS}"]["StateChange:state"] if s]
    assert states[0] == ["tracking"]

    # The text panel: the run, Table I of the logged errors, the configuration.
    text = data[f"/{viewers.DESCRIPTION}"]["TextDocument:text"][0][0]
    assert text.startswith("# helix")
    assert "Table I" in text and "paper" in text and "**gains**" in text


def test_the_swimmer_is_drawn_to_scale(run: tuple[Path, Path]) -> None:
    """The body spans the swimmer's ends (14 mm) about the tracked point, the preset's centre
    of mass (the core's `Swimmer.ends`); the tail is the helix of radius 0.4 mm, 5 turns of
    2.6 mm, the head a 1 mm cylinder."""
    log, rrd = run
    assert pf.log.read(log).config()["tracked_point"] == "centre_of_mass"
    data = columns(rrd)
    tail = np.array(data[f"/{viewers.SWIMMER}/tail"]["LineStrips3D:strips"][0][0])
    swimmer = pf.Swimmer()
    back, front = swimmer.ends
    length = front - back
    assert length == pytest.approx(14e-3, rel=1e-9)
    np.testing.assert_allclose(np.hypot(tail[:, 1], tail[:, 2]), 0.4e-3, rtol=1e-6)
    assert tail[0, 0] == pytest.approx(back, rel=1e-6)
    assert tail[-1, 0] - tail[0, 0] == pytest.approx(5 * 2.6e-3, rel=1e-6)
    head = data[f"/{viewers.SWIMMER}/head"]
    assert head["Capsules3D:lengths"][0] == [pytest.approx(1e-3)]


def test_the_recording_has_the_blueprint(run: tuple[Path, Path]) -> None:
    """The .rrd carries a blueprint recording made the default, with the views' origins."""
    _, rrd = run
    rerun = shutil.which("rerun", path=str(Path(sys.executable).parent))
    assert rerun is not None
    printed = subprocess.run([rerun, "rrd", "print", "--verbose", str(rrd)], check=True,
                             capture_output=True, text=True, timeout=120).stdout
    assert "make_default: true" in printed
    for origin in [viewers.WORLD, viewers.DISTANCE_ERRORS, viewers.ANGLE_ERRORS,
                   viewers.FIELD_PLOT, viewers.CURRENTS_PLOT, viewers.STATUS,
                   viewers.DESCRIPTION]:
        assert f"/{origin}" in printed, origin


def test_time_is_experiment_time_or_wall_time() -> None:
    """A simulated log's times are a duration timeline from 0; wall-clock times (after 2001)
    become a duration from the first step plus a timestamp timeline."""
    import rerun as rr

    for start, wall in [(0.0, False), (1.8e9, True)]:
        recording = rr.RecordingStream("pathfollow-test")
        stream = recording.memory_recording()
        scene = viewers.RerunScene(recording, viewers.Scene())
        n = 3
        steps = viewers.Steps(
            time=start + np.array([0.5, 0.54, 0.58]), measured_position=np.zeros((n, 3)),
            measured_axis=np.tile([1.0, 0, 0], (n, 1)), desired_axis=np.tile([1.0, 0, 0], (n, 1)),
            field=np.zeros((n, 3)), errors={e: np.zeros(n) for e in
                                            ("d_y", "d_z", "theta_de", "theta_ie")},
            status=np.zeros(n))
        scene.log_steps(steps)
        assert scene.wall_clock is wall
        assert scene.start == (start + 0.5 if wall else 0.0)
        recording.flush()
        del stream


def test_live_rows_give_the_same_paths_as_a_replay(tmp_path: Path, run: tuple[Path, Path]) -> None:
    """Steps logged one at a time (a live loop) give the same travelled-path segments as all
    at once (a replay): the segments continue across calls."""
    import rerun as rr

    log, _ = run
    data = pf.log.read(log)
    steps = viewers.steps_from_log(data)
    assert steps is not None
    live = tmp_path / "live.rrd"
    recording = viewers.recording_stream()
    recording.save(live)
    scene = viewers.RerunScene(recording, viewers.scene_from_log(data, steps))
    for k in range(len(steps)):
        if k % 2:
            scene.log_steps(steps.rows(k, k + 1))
        else:  # as a live loop would give them: values
            assert steps.true_position is not None and steps.true_axis is not None
            scene.log_steps(viewers.Steps.single(
                steps.time[k], steps.measured_position[k], steps.measured_axis[k],
                steps.desired_axis[k], steps.field[k], {e: v[k] for e, v in steps.errors.items()},
                int(steps.status[k]), steps.true_position[k], steps.true_axis[k]))
    recording.flush()
    recording.disconnect()
    del rr
    strips = [s[0] for s in columns(live)[f"/{viewers.MEASURED_PATH}"]["LineStrips3D:strips"] if s]
    assert len(strips) == len(steps) - 1
    np.testing.assert_allclose(np.array(strips)[:, 1], steps.measured_position[1:], atol=2e-9)


def test_the_log_draws_in_the_viewers_colours(run: tuple[Path, Path]) -> None:
    """The MCAP log's scene entities use the same colours as the Rerun scene and the plots."""
    log, _ = run
    messages = official(log)

    def rgb(colour: Any) -> tuple[int, int, int]:
        return (round(colour.r * 255), round(colour.g * 255), round(colour.b * 255))

    reference = messages["/scene/reference_path"][0][1].entities[0]
    assert rgb(reference.lines[0].color) == viewers.COLORS["reference"]
    trail = messages["/scene/travelled_path"][-1][1].entities[0]
    assert rgb(trail.lines[0].color) == viewers.COLORS["measured"]
    arrows = messages["/scene/arrows"][-1][1].entities[0].arrows
    assert [rgb(a.color) for a in arrows] == [viewers.COLORS["desired_axis"],
                                              viewers.COLORS["field"]]


def test_each_travelled_path_message_is_the_whole_path(run: tuple[Path, Path]) -> None:
    """Foxglove shows the latest message of a topic after a seek: each travelled-path message
    replaces the previous one (same id, no deletions, no lifetime) and starts at the first
    measured position."""
    log, _ = run
    messages = official(log)
    first = messages["/control"][0][1].measured.position
    trail = messages["/scene/travelled_path"]
    assert len(trail) >= DURATION / 0.5 - 1
    for _, update in trail:
        assert len(update.deletions) == 0 and len(update.entities) == 1
        entity = update.entities[0]
        assert (entity.id, entity.frame_id) == ("travelled_path", "world")
        assert entity.lifetime.seconds == 0 and entity.lifetime.nanos == 0
        start = entity.lines[0].points[0]
        assert (start.x, start.y, start.z) == (first.x, first.y, first.z)


def test_the_foxglove_layout_names_what_the_log_has(run: tuple[Path, Path], tmp_path: Path) -> None:
    """Every topic of the layout's 3D panel is a topic of the log, and every plotted message
    path (``/topic.field.sub``) is a field of the decoded messages."""
    log, _ = run
    data = pf.log.read(log)
    target = viewers.write_foxglove_layout(data, tmp_path / "layout.json")
    layout = json.loads(target.read_text())
    messages = official(log)
    three_d = layout["configById"]["3D!pathfollow"]
    assert set(three_d["topics"]) <= set(messages)
    assert three_d["cameraState"]["near"] < 0.01  # the scene is centimetres wide
    for panel, config in layout["configById"].items():
        for entry in config.get("paths", []):
            topic, _, field_path = entry["value"].partition(".")
            assert topic in messages, (panel, entry)
            value: Any = messages[topic][-1][1]
            for part in field_path.split("."):
                value = getattr(value, part)
            assert isinstance(value, (int, float)), (panel, entry)
    # The layout tree names each panel once.
    def leaves(node: Any) -> list[str]:
        return [node] if isinstance(node, str) else leaves(node["first"]) + leaves(node["second"])
    assert sorted(leaves(layout["layout"])) == sorted(layout["configById"])


def test_replay_writes_the_rerun_recording_and_the_layout(
    run: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    log, _ = run
    copy = tmp_path / "copy.mcap"
    shutil.copy(log, copy)
    assert main(["replay", str(copy), "--rerun", "--foxglove-layout"]) == 0
    out = capsys.readouterr().out
    assert (tmp_path / "copy.rrd").stat().st_size > 10_000
    assert (tmp_path / "copy.foxglove.json").exists()
    assert "rerun " + str(tmp_path / "copy.rrd") in out


def test_a_damaged_log_converts_what_is_readable(
    run: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A log cut in the middle (a crashed writer) converts up to its last whole chunk; the
    replay says where reading stopped and how far the recording goes."""
    log, _ = run
    cut = tmp_path / "cut.mcap"
    data = log.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    assert main(["replay", str(cut), "--rerun", str(tmp_path / "cut.rrd")]) == 0
    captured = capsys.readouterr()
    assert re.search(r"warning: .*at byte \d+", captured.err), captured.err
    assert "incomplete" in captured.out
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", LogWarning)
        read = pf.log.read(cut)
    assert caught
    steps = viewers.steps_from_log(read)
    assert steps is not None and 0 < len(steps) < DURATION * 25
    strips = [s for s in columns(tmp_path / "cut.rrd")[f"/{viewers.MEASURED_PATH}"]
              ["LineStrips3D:strips"] if s]
    assert len(strips) == len(steps) - 1
    # From Python: the same warning.
    with pytest.warns(LogWarning, match=r"at byte \d+"):
        viewers.to_rerun(cut, tmp_path / "cut2.rrd")


def test_replay_without_a_sink_is_refused() -> None:
    with pytest.raises(ValueError, match="nowhere"):
        viewers.write_rerun({}, None)


def test_serving_gives_a_web_viewer_url(run: tuple[Path, Path]) -> None:
    """``serve`` hosts the gRPC server and the wheel's web viewer in this process: the URL's
    page is the Rerun viewer, pointed at the gRPC server."""
    import socket
    import urllib.parse
    import urllib.request

    def free() -> int:
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            return int(s.getsockname()[1])

    log, _ = run
    web, grpc = free(), free()
    data = pf.log.read(log)
    scene = viewers.scene_from_log(data)
    recording, url = viewers.open_rerun(scene, serve=True, web_port=web, grpc_port=grpc)
    try:
        assert url is not None and url.startswith(f"http://127.0.0.1:{web}/?url=")
        # The gRPC endpoint's path is Rerun's: `/proxy` up to 0.46, `/relay` from 0.47 (which
        # still accepts `/proxy`).
        target = urllib.parse.unquote(url.split("url=")[1])
        assert target in (f"rerun+http://127.0.0.1:{grpc}/proxy",
                          f"rerun+http://127.0.0.1:{grpc}/relay"), target
        with urllib.request.urlopen(url, timeout=30) as page:
            assert b"Rerun" in page.read()
    finally:
        recording.disconnect()


@pytest.fixture(scope="module")
def rig_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """A short run on the eight-coil rig, one coil failed: its log and Rerun recording."""
    folder = tmp_path_factory.mktemp("rig_viewers")
    log = folder / "rig.mcap"
    coils = pf.CoilSystem.eight_coil().with_channel_limit(6, 0.0)
    pf.simulate(pf.experiments.helix().replace(coils=coils), duration=1.0, log=log,
                progress=False)
    rrd = folder / "rig.rrd"
    assert viewers.to_rerun(log, rrd) is None
    return log, rrd


def test_a_rigs_currents_are_one_series_per_channel(rig_run: tuple[Path, Path],
                                                    tmp_path: Path) -> None:
    """The rig's eight channel currents, decoded by the official reader from the log, are the
    recording's currents plot (one series per channel) and the Foxglove layout's paths."""
    log, rrd = rig_run
    messages = official(log)
    logged = np.array([list(m.currents) for _, m in messages["/sample/channels"]])
    assert logged.shape[1] == 8 and len(logged) == len(messages["/sample"]) > 50
    assert np.all(logged[:, 6] == 0.0) and np.abs(logged).max() > 0.1
    data = pf.log.read(log)
    assert viewers.channel_count(data) == 8
    samples = viewers.samples_from_log(data)
    assert samples is not None and samples.currents.shape == logged.shape
    np.testing.assert_array_equal(samples.currents, logged)
    plotted = np.array([v for v in columns(rrd)[f"/{viewers.CURRENTS_PLOT}"]["Scalars:scalars"]
                        if v])
    np.testing.assert_array_equal(plotted, logged)
    layout = json.loads(viewers.write_foxglove_layout(data, tmp_path / "layout.json").read_text())
    paths = [p["value"] for p in layout["configById"]["Plot!currents"]["paths"]]
    assert paths == [f"/sample/channels.currents[{k}]" for k in range(8)]
    # A log of the pairs keeps the pairs' three series.
    assert viewers.channel_count({}) == 0
