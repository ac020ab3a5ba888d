"""What a viewer shows of a run: a Rerun recording with its default blueprint, and a Foxglove
layout for the MCAP log.

- **Rerun** (``pip install 'pathfollow[rerun]'``): :func:`to_rerun` converts a log into a
  recording (an ``.rrd`` file, a spawned native viewer, or a web viewer served from here) that
  opens on one screen: a 3D view (the reference path, the measured and true travelled paths,
  the swimmer's body to scale at its measured and true poses, the desired axis and the field
  as arrows, the coils' axes), time series of ``d_y, d_z`` (um), ``theta_de, theta_ie`` (rad),
  the field (mT), the coil currents (A) and the controller's status, and a text panel with the
  run's configuration and its Table I numbers. Time is the ``time`` timeline, a duration in
  seconds of experiment time; a log in wall-clock time (timestamps after 2001) also gets a
  ``wall_time`` timeline of real timestamps.
- **Foxglove**: :func:`foxglove_layout` is a layout (JSON, import it with *Layouts -> Import
  from file*) with a 3D panel of the log's scene topics and plots of the same quantities;
  :func:`write_foxglove_layout` writes it beside a log.

Both are built from values, not files, so that a live stream looks like a replay:
:func:`open_rerun` opens a recording stream with the blueprint (a file, a spawned viewer, a
served web viewer), :class:`RerunScene` logs a run's entities into it as control steps and
coil samples arrive (:meth:`Steps.single` / :meth:`Samples.single` from a camera loop's
values, or many rows at a time), and :func:`rerun_blueprint` / :func:`foxglove_layout` take
the scene's description (:class:`Scene`), not a log. :func:`to_rerun` is these three applied to a log read with
:func:`pathfollow.log.read`.

Every column of a log is read through :data:`LOG_COLUMNS`: a renamed column is a one-line
change there.
"""

from __future__ import annotations

import json
import math
import os
import urllib.parse
import uuid
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    import rerun as rr
    import rerun.blueprint as rrb

Array = npt.NDArray[np.float64]

#: Seconds of field and current shown before the time cursor (the field turns at ~3 Hz).
FIELD_WINDOW = 3.0
#: Log times from this on (s since the epoch, 2001-09-09) are taken as wall-clock time.
WALL_CLOCK_AFTER = 1e9


@dataclass(frozen=True)
class LogColumns:
    """The topics and columns of a log (``pathfollow.log.read``) the viewers use: vectors are
    ``<prefix><separator>x`` etc."""

    control: str = "/control"
    sample: str = "/sample"
    reference: str = "/scene/reference_path"
    travelled_path: str = "/scene/travelled_path"
    arrows: str = "/scene/arrows"
    measured_pose: str = "/measured/pose"
    true_pose: str = "/true/pose"
    time: str = "time"
    # The names of pathfollow.names (docs/names.md): vectors are <prefix>_x, _y, _z.
    measured_position: str = "measured"
    measured_axis: str = "measured_axis"
    true_position: str = "true"
    true_axis: str = "true_axis"
    desired_axis: str = "command_axis"
    field_command: str = "field"
    errors: tuple[tuple[str, str], ...] = (
        ("d_y", "d_y"),
        ("d_z", "d_z"),
        ("theta_de", "theta_de"),
        ("theta_ie", "theta_ie"),
    )
    status: str = "status_code"
    sampled_field: str = "field"
    currents: str = "current"
    #: Channel metadata key prefix of the status names (``status.<code>`` = name).
    status_name_prefix: str = "status."
    separator: str = "_"

    def xyz(self, prefix: str) -> list[str]:
        return [f"{prefix}{self.separator}{c}" for c in "xyz"]


#: The one place where the viewers name a log's columns.
LOG_COLUMNS = LogColumns()

#: Foxglove message paths (``/topic.field.sub``) of the plots: the MCAP file's protobuf field
#: names, which stay as they are whatever :func:`pathfollow.log.read` calls its columns.
FOXGLOVE_PATHS: dict[str, str] = {
    "d_y": "/control.error.d_y",
    "d_z": "/control.error.d_z",
    "theta_de": "/control.error.theta_de",
    "theta_ie": "/control.error.theta_ie",
    "status": "/control.status",
    **{f"field_{c}": f"/sample.field.{c}" for c in "xyz"},
    **{f"current_{c}": f"/sample.currents.{c}" for c in "xyz"},
}

#: Colours (RGB 0-255), shared by the Rerun scene, the plots' series and the tests that look
#: for them in screenshots: the paper's figures' reference red, measured blue, true grey.
COLORS: dict[str, tuple[int, int, int]] = {
    "reference": (214, 39, 40),
    "measured": (31, 119, 180),
    "true": (150, 150, 150),
    "desired_axis": (44, 160, 44),
    "field": (255, 127, 14),
    "x": (230, 60, 160),
    "y": (40, 190, 200),
    "z": (140, 90, 230),
    "d_y": (31, 119, 180),
    "d_z": (255, 127, 14),
    "theta_de": (44, 160, 44),
    "theta_ie": (188, 140, 30),
}

#: Entity paths of the Rerun recording.
WORLD = "world"
REFERENCE = "world/reference_path"
MEASURED_PATH = "world/travelled/measured"
TRUE_PATH = "world/travelled/true"
SWIMMER = "world/swimmer"
TRUE_SWIMMER = "world/swimmer_true"
DESIRED_AXIS = "world/arrows/desired_axis"
FIELD_ARROW = "world/arrows/field"
COILS = "world/coils"
DISTANCE_ERRORS = "plots/distance_errors"
ANGLE_ERRORS = "plots/angle_errors"
FIELD_PLOT = "plots/field"
CURRENTS_PLOT = "plots/currents"
STATUS = "plots/status"
DESCRIPTION = "run/description"
#: The experiment-time timeline (a duration, s) and the wall-clock one (timestamps).
TIMELINE = "time"
WALL_TIMELINE = "wall_time"


@dataclass(frozen=True)
class SwimmerShape:
    """The drawn body: a helix (the tail) and a cylinder head on the axis, to scale. Lengths
    in m; ``tail`` and ``head`` are the axial positions of the body's two ends relative to the
    tracked point (the pose's position), negative towards the tail."""

    tail: float = -12.77e-3
    head: float = 1.23e-3
    helix_radius: float = 0.4e-3
    filament_radius: float = 0.1e-3
    pitch: float = 2.6e-3
    turns: float = 5.0
    head_length: float = 1e-3
    head_diameter: float = 1e-3

    @classmethod
    def of(cls, swimmer: Any, tracked_offset: float = 0.0) -> SwimmerShape:
        """The shape of a ``pathfollow.Swimmer``, drawn about the point ``tracked_offset`` (m,
        along the axis from its centre of mass towards the head) that the poses track."""
        p = swimmer.parameters
        tail, head = swimmer.ends
        return cls(
            tail=tail - tracked_offset,
            head=head - tracked_offset,
            helix_radius=p["helix_radius"],
            filament_radius=p["filament_radius"],
            pitch=p["pitch"],
            turns=p["turns"],
            head_length=p["head_length"] if p["head"] else 0.0,
            head_diameter=p["head_diameter"] if p["head"] else 0.0,
        )

    @property
    def length(self) -> float:
        """Body length (m), tail to head."""
        return self.head - self.tail

    def helix_points(self, per_turn: int = 24) -> Array:
        """The tail's centre line in the body frame (x = the axis, m), from the tail end."""
        count = max(2, int(math.ceil(self.turns * per_turn)) + 1)
        angle = np.linspace(0.0, 2.0 * math.pi * self.turns, count)
        x = self.tail + self.pitch * angle / (2.0 * math.pi)
        return np.column_stack(
            [x, self.helix_radius * np.cos(angle), self.helix_radius * np.sin(angle)]
        )


@dataclass
class Scene:
    """What does not change during a run: the reference path, the swimmer's shape, the coils'
    centre, the arrows' scales, and a text description (Markdown)."""

    #: Points (m, world) of the reference path, (M, 3), or None.
    reference: Array | None = None
    swimmer: SwimmerShape = field(default_factory=SwimmerShape)
    #: Centre of the coils (m, world): their axes are drawn there.
    coils_centre: tuple[float, float, float] = (0.0, 0.0, 0.0)
    #: Drawn length (m) of the desired-axis arrow.
    axis_arrow_length: float = 0.02
    #: Drawn length per tesla (m/T) of the field arrow (10 mT draws 20 mm), as in the log.
    field_arrow_scale: float = 2.0
    #: Names of the controller's status codes.
    status_names: dict[int, str] = field(default_factory=dict)
    #: Markdown text of the run (configuration, Table I).
    description: str = ""
    title: str = "pathfollow"
    #: Start and end (s, on the ``time`` timeline) of a finished run: the error plots show it
    #: whole. None (live): they follow the data.
    time_span: tuple[float, float] | None = None

    def extent(self) -> tuple[Array, float]:
        """Centre (m) and radius (m) of the reference path's bounding box (origin, 5 cm
        without one): where the cameras of the viewers look."""
        if self.reference is None or len(self.reference) == 0:
            return np.zeros(3), 0.05
        low, high = self.reference.min(axis=0), self.reference.max(axis=0)
        return 0.5 * (low + high), max(float(np.linalg.norm(high - low)) * 0.5, 1e-3)


@dataclass
class Steps:
    """Control steps, one row each (N rows): ``time`` (s), positions and unit axes (m, world,
    (N, 3)), the desired axis (unit), the field command (T), the errors (``d_y``, ``d_z`` in m,
    ``theta_de``, ``theta_ie`` in rad) and status codes; the true pose when known."""

    time: Array
    measured_position: Array
    measured_axis: Array
    desired_axis: Array
    field: Array
    errors: dict[str, Array]
    status: Array
    true_position: Array | None = None
    true_axis: Array | None = None

    def __len__(self) -> int:
        return len(self.time)

    def rows(self, start: int, stop: int) -> Steps:
        """Rows ``start:stop``."""
        def cut(a: Array | None) -> Array | None:
            return None if a is None else a[start:stop]

        return Steps(
            time=self.time[start:stop], measured_position=self.measured_position[start:stop],
            measured_axis=self.measured_axis[start:stop],
            desired_axis=self.desired_axis[start:stop], field=self.field[start:stop],
            errors={k: v[start:stop] for k, v in self.errors.items()},
            status=self.status[start:stop], true_position=cut(self.true_position),
            true_axis=cut(self.true_axis))

    @classmethod
    def single(
        cls,
        time: float,
        measured_position: npt.ArrayLike,
        measured_axis: npt.ArrayLike,
        desired_axis: npt.ArrayLike,
        field: npt.ArrayLike,
        errors: Mapping[str, float],
        status: int = 0,
        true_position: npt.ArrayLike | None = None,
        true_axis: npt.ArrayLike | None = None,
    ) -> Steps:
        """One control step from its values (a live loop's camera frame): ``time`` (s),
        positions (m) and axes (world), the field command (T), ``errors`` with ``d_y``,
        ``d_z`` (m), ``theta_de``, ``theta_ie`` (rad) (missing ones are NaN), the status code."""
        def row(v: npt.ArrayLike | None) -> Array | None:
            return None if v is None else _rows(v, 3)

        return cls(
            time=np.array([float(time)]), measured_position=_rows(measured_position, 3),
            measured_axis=_rows(measured_axis, 3), desired_axis=_rows(desired_axis, 3),
            field=_rows(field, 3),
            errors={e: np.array([float(errors.get(e, math.nan))])
                    for e in ("d_y", "d_z", "theta_de", "theta_ie")},
            status=np.array([float(status)]), true_position=row(true_position),
            true_axis=row(true_axis))


@dataclass
class Samples:
    """Coil-driver samples (N rows): ``time`` (s), the field at the swimmer (T, (N, 3)) and the
    coil currents (A, (N, 3) for the pairs, (N, channels) for an N-coil rig)."""

    time: Array
    field: Array
    currents: Array

    def __len__(self) -> int:
        return len(self.time)

    @classmethod
    def single(cls, time: float, field: npt.ArrayLike, currents: npt.ArrayLike) -> Samples:
        """One coil-driver sample: ``time`` (s), field (T), currents (A, the pairs' 3 or one per
        channel of a rig)."""
        return cls(time=np.array([float(time)]), field=_rows(field, 3),
                   currents=_rows(currents).reshape(1, -1))


def _rows(values: npt.ArrayLike, width: int | None = None) -> Array:
    a = np.asarray(values, dtype=np.float64)
    if width is not None:
        a = a.reshape(-1, width)
    return a


def _xyz(columns: Mapping[str, Any], prefix: str) -> Array | None:
    names = LOG_COLUMNS.xyz(prefix)
    if not all(n in columns for n in names):
        return None
    values = np.column_stack([np.asarray(columns[n], dtype=np.float64) for n in names])
    return None if values.size and np.all(np.isnan(values)) else values


def steps_from_log(data: Mapping[str, Any]) -> Steps | None:
    """The control steps of a log read with :func:`pathfollow.log.read` (None without any)."""
    c = LOG_COLUMNS
    control = data.get(c.control)
    if control is None or len(control[c.time]) == 0:
        return None
    measured = _xyz(control, c.measured_position)
    axis = _xyz(control, c.measured_axis)
    desired = _xyz(control, c.desired_axis)
    command = _xyz(control, c.field_command)
    if measured is None or axis is None or desired is None or command is None:
        return None
    n = len(control[c.time])
    return Steps(
        time=np.asarray(control[c.time], dtype=np.float64),
        measured_position=measured,
        measured_axis=axis,
        desired_axis=desired,
        field=command,
        errors={
            name: np.asarray(control[column], dtype=np.float64)
            if column in control else np.full(n, np.nan)
            for name, column in c.errors
        },
        status=np.asarray(control.get(c.status, np.zeros(n)), dtype=np.float64),
        true_position=_xyz(control, c.true_position),
        true_axis=_xyz(control, c.true_axis),
    )


#: An N-coil rig's channel currents in a log (``pathfollow.ChannelSample``, with ``/sample``).
CHANNELS_TOPIC = "/sample/channels"


def channel_count(data: Mapping[str, Any]) -> int:
    """The number of channel currents of an N-coil rig's log (``/sample/channels``), 0 for a
    log of the three pairs."""
    table = data.get(CHANNELS_TOPIC)
    if table is None:
        return 0
    count = 0
    while f"currents.{count}" in table:
        count += 1
    return count


def _channel_currents(data: Mapping[str, Any], n: int) -> Array | None:
    """A rig's currents (A, (n, channels)) when the log has them for every ``/sample`` row."""
    count = channel_count(data)
    table = data.get(CHANNELS_TOPIC)
    if count == 0 or table is None or len(table["time"]) != n:
        return None
    return np.column_stack([np.asarray(table[f"currents.{k}"], dtype=np.float64)
                            for k in range(count)])


def samples_from_log(data: Mapping[str, Any]) -> Samples | None:
    """The coil-driver samples of a log (None without any): with an N-coil rig's channel
    currents (``/sample/channels``) in place of the pairs' when it has them."""
    c = LOG_COLUMNS
    sample = data.get(c.sample)
    if sample is None or len(sample[c.time]) == 0:
        return None
    sampled = _xyz(sample, c.sampled_field)
    n = len(sample[c.time])
    currents = _channel_currents(data, n)
    if currents is None:
        currents = _xyz(sample, c.currents)
    return Samples(
        time=np.asarray(sample[c.time], dtype=np.float64),
        field=sampled if sampled is not None else np.full((n, 3), np.nan),
        currents=currents if currents is not None else np.full((n, 3), np.nan),
    )


def _reference_from_log(data: Mapping[str, Any]) -> Array | None:
    scene = data.get(LOG_COLUMNS.reference)
    if scene is None or len(scene["x"]) == 0:
        return None
    # The last reference logged replaces the earlier ones.
    last = scene["log_time_ns"] == scene["log_time_ns"][-1]
    return np.column_stack([np.asarray(scene[c], dtype=np.float64)[last] for c in "xyz"])


def _status_names(data: Mapping[str, Any]) -> dict[int, str]:
    metadata = getattr(data, "channel_metadata", {}).get(LOG_COLUMNS.control, {})
    prefix = LOG_COLUMNS.status_name_prefix
    names: dict[int, str] = {}
    for key, value in metadata.items():
        if key.startswith(prefix) and key[len(prefix):].isdigit():
            names[int(key[len(prefix):])] = value
    return names


def _swimmer_shape(config: Mapping[str, Any] | None) -> SwimmerShape:
    """The body drawn for a run's configuration (its ``swimmer`` and ``tracked_point``), or
    the default swimmer's."""
    from pathfollow import Swimmer

    swimmer = config.get("swimmer") if isinstance(config, Mapping) else None
    if not isinstance(swimmer, Mapping):
        return SwimmerShape()
    keys = {  # config key -> Swimmer keyword
        "helix_radius_m": "helix_radius",
        "helix_filament_radius_m": "filament_radius",
        "helix_pitch_m": "pitch",
        "helix_turns": "turns",
        "helix_density_kg_m3": "helix_density",
        "head_length_m": "head_length",
        "head_diameter_m": "head_diameter",
        "head_density_kg_m3": "head_density",
    }
    try:
        kwargs: dict[str, Any] = {k: float(swimmer[c]) for c, k in keys.items() if c in swimmer}
        if kwargs.get("head_length", 1.0) == 0.0:
            kwargs["head"] = False
        body = Swimmer(**kwargs)
    except (TypeError, ValueError):
        return SwimmerShape()
    tail, head = body.ends
    tracked = str(config.get("tracked_point", "body_centre")) if config else "body_centre"
    offset = 0.0
    if tracked == "body_centre":
        offset = 0.5 * (tail + head)
    elif tracked.startswith("axial_offset"):
        try:
            offset = float(tracked.split()[1])
        except (IndexError, ValueError):
            offset = 0.0
    return SwimmerShape.of(body, offset)


def _significant(x: float) -> str:
    return f"{x:.4g}"


def describe(data: Mapping[str, Any], steps: Steps | None) -> str:
    """The text panel of a run (Markdown): its name, Table I of the logged (measured) errors,
    and the configuration, section by section."""
    from pathfollow.table import PAPER, ErrorStatistics, ErrorTable

    run = getattr(data, "run", {})
    config = data.config() if hasattr(data, "config") else None
    experiment = run.get("experiment", "")
    lines = [f"# {experiment or 'run'}", ""]
    path = getattr(data, "path", None)
    if path:
        lines += [f"Log: `{path}`" + ("" if getattr(data, "complete", True) else
                                       " (incomplete: read as far as it is valid)"), ""]
    if steps is not None and len(steps):
        table = ErrorTable(
            measured=ErrorStatistics.of(*(steps.errors[e] for e in
                                          ("d_y", "d_z", "theta_de", "theta_ie"))),
            paper=PAPER.get(experiment),
            label=experiment or "log",
        )
        lines += [
            f"{len(steps)} control steps, {steps.time[-1] - steps.time[0]:.1f} s.",
            "",
            "## Table I (errors the controller measured)",
            "",
            str(table),
            "",
        ]
    if isinstance(config, Mapping):
        lines += ["## Configuration", ""]
        for section, value in config.items():
            if isinstance(value, Mapping):
                lines.append(f"**{section}**: " + ", ".join(
                    f"{k} = {_json_text(v)}" for k, v in value.items()))
            else:
                lines.append(f"**{section}**: {_json_text(value)}")
            lines.append("")
    elif run:
        lines += ["## Run", ""] + [f"- {k} = {v}" for k, v in sorted(run.items())]
    return "\n".join(lines)


def _json_text(value: object) -> str:
    if isinstance(value, float):
        return _significant(value)
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k}: {_json_text(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_json_text(v) for v in value) + "]"
    return json.dumps(value) if not isinstance(value, str) else value


def scene_from_log(data: Mapping[str, Any], steps: Steps | None = None) -> Scene:
    """The :class:`Scene` of a log read with :func:`pathfollow.log.read`."""
    config = data.config() if hasattr(data, "config") else None
    coils = config.get("coils", {}) if isinstance(config, Mapping) else {}
    centre = coils.get("centre_m", (0.0, 0.0, 0.0)) if isinstance(coils, Mapping) else None
    try:
        cx, cy, cz = (float(v) for v in centre)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        cx, cy, cz = 0.0, 0.0, 0.0
    run = getattr(data, "run", {})
    span = None
    if steps is not None and len(steps):
        wall = steps.time[0] >= WALL_CLOCK_AFTER
        start = float(steps.time[0]) if wall else 0.0
        span = (float(steps.time[0]) - start, float(steps.time[-1]) - start)
    return Scene(
        time_span=span,
        reference=_reference_from_log(data),
        swimmer=_swimmer_shape(config if isinstance(config, Mapping) else None),
        coils_centre=(cx, cy, cz),
        status_names=_status_names(data),
        description=describe(data, steps),
        title=run.get("experiment", "") or "pathfollow",
    )


# ---------------------------------------------------------------------------------------------
# Rerun


def _import_rerun() -> Any:
    try:
        import rerun
    except ImportError as e:  # pragma: no cover - the message is the point
        raise ImportError(
            "Rerun recordings need the rerun-sdk: pip install 'pathfollow[rerun]'"
        ) from e
    return rerun


def _quaternions(axes: Array) -> Array:
    """Unit quaternions (x, y, z, w) of the shortest rotations taking x onto each axis (as the
    log's orientations); half a turn about z for -x."""
    n = axes / np.linalg.norm(axes, axis=1, keepdims=True)
    w = 1.0 + n[:, 0]
    q = np.column_stack([np.zeros(len(n)), -n[:, 2], n[:, 1], w])
    flipped = w < 1e-12
    q[flipped] = (0.0, 0.0, 1.0, 0.0)
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def _ui_radius(points: float) -> float:
    # A negative radius is in UI points in Rerun: lines stay visible at any zoom.
    return -points


class RerunScene:
    """A run's entities in a Rerun recording (any ``rerun.RecordingStream``: a file, a spawned
    viewer, a gRPC server), for a replay or a live run alike.

    Creating it logs the static part (:class:`Scene`); :meth:`log_steps` and
    :meth:`log_samples` then take rows as they come (one per camera frame live, all at once in
    a replay), in time order. The travelled paths are segments between consecutive steps, shown
    from the start up to the time cursor by :func:`rerun_blueprint`.
    """

    def __init__(self, recording: rr.RecordingStream, scene: Scene,
                 *, wall_clock: bool | None = None, start: float | None = None) -> None:
        self.rr = _import_rerun()
        self.recording = recording
        self.scene = scene
        #: Whether times are wall-clock seconds since the epoch (None: decided by the first
        #: time seen, see :data:`WALL_CLOCK_AFTER`).
        self.wall_clock = wall_clock
        #: The time (s) that is 0 on the ``time`` timeline.
        self.start = start
        self._last: dict[str, Array] = {}
        self._status: float | None = None
        self._log_static()

    # -- time ---------------------------------------------------------------------------------

    def _times(self, time: Array) -> list[Any]:
        rr = self.rr
        if self.wall_clock is None:
            self.wall_clock = bool(len(time) and time[0] >= WALL_CLOCK_AFTER)
        if self.start is None:
            self.start = float(time[0]) if self.wall_clock and len(time) else 0.0
        columns = [rr.TimeColumn(TIMELINE, duration=time - self.start)]
        if self.wall_clock:
            columns.append(rr.TimeColumn(WALL_TIMELINE, timestamp=time))
        return columns

    def _send(self, entity: str, time: Array, columns: Any) -> None:
        if len(time):
            self.rr.send_columns(entity, indexes=self._times(time), columns=columns,
                                 recording=self.recording)

    # -- static -------------------------------------------------------------------------------

    def _log_static(self) -> None:
        rr, rec, scene = self.rr, self.recording, self.scene
        rec.log(WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        if scene.reference is not None and len(scene.reference) >= 2:
            rec.log(REFERENCE, rr.LineStrips3D([scene.reference], colors=[COLORS["reference"]],
                                               radii=[_ui_radius(1.5)]), static=True)
        for entity, colour in [(SWIMMER, COLORS["measured"]), (TRUE_SWIMMER, COLORS["true"])]:
            self._log_body(entity, colour)
        length = 0.5 * scene.axis_arrow_length
        rec.log(COILS, rr.Arrows3D(origins=[scene.coils_centre] * 3,
                                   vectors=np.eye(3) * length,
                                   colors=[COLORS["x"], COLORS["y"], COLORS["z"]],
                                   labels=["coil x", "coil y", "coil z"],
                                   radii=[_ui_radius(1.0)]), static=True)
        for entity, colour, label in [(DESIRED_AXIS, COLORS["desired_axis"], "desired axis"),
                                      (FIELD_ARROW, COLORS["field"], "field")]:
            rec.log(entity, rr.Arrows3D.from_fields(
                colors=[colour], labels=[label], radii=[_ui_radius(1.5)]), static=True)
        for entity, colour in [(MEASURED_PATH, COLORS["measured"]),
                               (TRUE_PATH, COLORS["true"])]:
            rec.log(entity, rr.LineStrips3D.from_fields(
                colors=[colour], radii=[_ui_radius(1.0)]), static=True)
        series = [
            (DISTANCE_ERRORS, ["d_y (um)", "d_z (um)"], ["d_y", "d_z"]),
            (ANGLE_ERRORS, ["theta_de (rad)", "theta_ie (rad)"], ["theta_de", "theta_ie"]),
            (FIELD_PLOT, ["B_x (mT)", "B_y (mT)", "B_z (mT)"], ["x", "y", "z"]),
            (CURRENTS_PLOT, ["I_x (A)", "I_y (A)", "I_z (A)"], ["x", "y", "z"]),
        ]
        for entity, names, colours in series:
            rec.log(entity, rr.SeriesLines(names=names, colors=[COLORS[c] for c in colours],
                                           widths=[1.5] * len(names)), static=True)
        if not hasattr(rr, "StateChange"):
            rec.log(STATUS, rr.SeriesLines(names=["status code"], colors=[(120, 120, 120)]),
                    static=True)
        if scene.description:
            rec.log(DESCRIPTION, rr.TextDocument(scene.description,
                                                 media_type=rr.MediaType.MARKDOWN), static=True)

    def _log_body(self, entity: str, colour: tuple[int, int, int]) -> None:
        rr, rec, shape = self.rr, self.recording, self.scene.swimmer
        radius = shape.filament_radius
        rec.log(f"{entity}/tail", rr.LineStrips3D([shape.helix_points()], colors=[colour],
                                                  radii=[radius]), static=True)
        if shape.head_length > 0:
            # A capsule's axis is its local z: a quarter turn about y lays it along x.
            rec.log(f"{entity}/head", rr.Capsules3D(
                lengths=[shape.head_length], radii=[0.5 * shape.head_diameter],
                translations=[[shape.head - shape.head_length, 0.0, 0.0]],
                quaternions=[[0.0, math.sqrt(0.5), 0.0, math.sqrt(0.5)]],
                colors=[colour]), static=True)
        rec.log(f"{entity}/axis", rr.Arrows3D(
            origins=[[shape.tail, 0.0, 0.0]], vectors=[[shape.length, 0.0, 0.0]],
            colors=[colour], radii=[_ui_radius(0.75)]), static=True)

    # -- per row ------------------------------------------------------------------------------

    def _segments(self, key: str, points: Array) -> tuple[Array, npt.NDArray[np.intp]]:
        """Segments from each point's predecessor (the last point of the previous call first)
        to it, and the index of the row each belongs to."""
        previous = self._last.get(key)
        chain = points if previous is None else np.vstack([previous[None, :], points])
        self._last[key] = points[-1]
        offset = 0 if previous is not None else 1
        segments = np.stack([chain[:-1], chain[1:]], axis=1)
        return segments, np.arange(offset, len(points))

    def log_steps(self, steps: Steps) -> None:
        """Logs control steps: swimmer poses, arrows, travelled paths, errors, status."""
        rr, scene = self.rr, self.scene
        if len(steps) == 0:
            return
        time = _rows(steps.time)
        measured = _rows(steps.measured_position, 3)
        self._pose(SWIMMER, time, measured, _rows(steps.measured_axis, 3))
        if steps.true_position is not None and steps.true_axis is not None:
            known = np.all(np.isfinite(steps.true_position), axis=1) & np.all(
                np.isfinite(steps.true_axis), axis=1)
            truth = _rows(steps.true_position, 3)[known]
            self._pose(TRUE_SWIMMER, time[known], truth, _rows(steps.true_axis, 3)[known])
            self._path(TRUE_PATH, "true", time[known], truth)
        self._path(MEASURED_PATH, "measured", time, measured)
        desired = _rows(steps.desired_axis, 3) * scene.axis_arrow_length
        command = _rows(steps.field, 3) * scene.field_arrow_scale
        for entity, vectors in [(DESIRED_AXIS, desired), (FIELD_ARROW, command)]:
            self._send(entity, time, rr.Arrows3D.columns(origins=measured, vectors=vectors))
        distances = np.column_stack([steps.errors["d_y"], steps.errors["d_z"]]) * 1e6
        angles = np.column_stack([steps.errors["theta_de"], steps.errors["theta_ie"]])
        for entity, values in [(DISTANCE_ERRORS, distances), (ANGLE_ERRORS, angles)]:
            self._send(entity, time, rr.Scalars.columns(scalars=values).partition(
                [values.shape[1]] * len(values)))
        self._log_status(time, _rows(steps.status))

    def _pose(self, entity: str, time: Array, position: Array, axis: Array) -> None:
        if len(time):
            self._send(entity, time, self.rr.Transform3D.columns(
                translation=position, quaternion=_quaternions(axis)))

    def _path(self, entity: str, key: str, time: Array, points: Array) -> None:
        if len(points) == 0:
            return
        segments, rows = self._segments(key, points)
        if len(rows):
            self._send(entity, time[rows], self.rr.LineStrips3D.columns(strips=segments))

    def _log_status(self, time: Array, status: Array) -> None:
        rr = self.rr
        # Only the changes: a state lane (or a step line) between them.
        changes = []
        for k, code in enumerate(status):
            if self._status is None or code != self._status:
                changes.append(k)
                self._status = float(code)
        if not changes:
            return
        names = [self.scene.status_names.get(int(status[k]), f"status {int(status[k])}")
                 if np.isfinite(status[k]) else "" for k in changes]
        if hasattr(rr, "StateChange"):
            self._send(STATUS, time[changes], rr.StateChange.columns(state=names))
        else:  # pragma: no cover - older rerun-sdk
            self._send(STATUS, time[changes], rr.Scalars.columns(scalars=status[changes]))

    def log_samples(self, samples: Samples) -> None:
        """Logs coil-driver samples: the field (mT) and the currents (A)."""
        if len(samples) == 0:
            return
        time = _rows(samples.time)
        # One series per pair, or per channel of a rig.
        currents = _rows(samples.currents).reshape(len(time), -1)
        for entity, values in [(FIELD_PLOT, _rows(samples.field, 3) * 1e3),
                               (CURRENTS_PLOT, currents)]:
            self._send(entity, time, self.rr.Scalars.columns(scalars=values).partition(
                [values.shape[1]] * len(values)))


def rerun_blueprint(scene: Scene | None = None) -> rrb.Blueprint:
    """The default layout of a run's recording: the 3D view and the text panel on the left,
    the five time series on the right, the time panel collapsed to its play bar."""
    _import_rerun()
    import rerun.blueprint as rrb

    scene = scene or Scene()
    centre, radius = scene.extent()
    # The travelled paths are segments: show every one from the start to the cursor.
    whole_past = rrb.VisibleTimeRanges(
        timeline=TIMELINE,
        start=rrb.TimeRangeBoundary.infinite(),
        end=rrb.TimeRangeBoundary.cursor_relative(),
    )
    eye = centre + radius * np.array([1.5, -1.8, 1.1])
    view_3d = rrb.Spatial3DView(
        origin=f"/{WORLD}",
        name="3D: reference (red), measured (blue), true (grey)",
        overrides={f"/{MEASURED_PATH}": whole_past, f"/{TRUE_PATH}": whole_past},
        line_grid=rrb.LineGrid3D(visible=True, spacing=0.005),
        eye_controls=rrb.EyeControls3D(position=tuple(eye), look_target=tuple(centre),
                                       eye_up=(0.0, 0.0, 1.0)),
    )
    # The field turns at a few hertz: its plots show the seconds around the cursor.
    around_cursor = rrb.VisibleTimeRanges(
        timeline=TIMELINE,
        start=rrb.TimeRangeBoundary.cursor_relative(seconds=-FIELD_WINDOW),
        end=rrb.TimeRangeBoundary.cursor_relative(),
    )
    whole_run = None
    if scene.time_span is not None:
        rr = _import_rerun()
        start, end = scene.time_span
        whole_run = rrb.TimeAxis(view_range=rr.TimeRange(
            start=rrb.TimeRangeBoundary.absolute(seconds=start),
            end=rrb.TimeRangeBoundary.absolute(seconds=end)))
    status_view: rrb.View
    if hasattr(rrb, "StateTimelineView"):
        status_view = rrb.StateTimelineView(origin=f"/{STATUS}", name="controller status",
                                            time_view=whole_run)
    else:  # pragma: no cover - older rerun-sdk
        status_view = rrb.TimeSeriesView(origin=f"/{STATUS}", name="controller status",
                                         axis_x=whole_run)
    plots = rrb.Vertical(
        rrb.TimeSeriesView(origin=f"/{DISTANCE_ERRORS}", name="d_y, d_z (um)", axis_x=whole_run),
        rrb.TimeSeriesView(origin=f"/{ANGLE_ERRORS}", name="theta_de, theta_ie (rad)",
                           axis_x=whole_run),
        rrb.TimeSeriesView(origin=f"/{FIELD_PLOT}", name=f"field at the swimmer (mT), "
                           f"last {FIELD_WINDOW:g} s", time_ranges=around_cursor),
        rrb.TimeSeriesView(origin=f"/{CURRENTS_PLOT}", name=f"coil currents (A), "
                           f"last {FIELD_WINDOW:g} s", time_ranges=around_cursor),
        status_view,
        row_shares=[1.0, 1.0, 1.0, 1.0, 0.6],
    )
    left = rrb.Vertical(
        view_3d,
        rrb.TextDocumentView(origin=f"/{DESCRIPTION}", name="run"),
        row_shares=[3.0, 1.0],
    )
    return rrb.Blueprint(
        rrb.Horizontal(left, plots, column_shares=[3.0, 2.0]),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", timeline=TIMELINE),
    )


def recording_stream(title: str = "pathfollow", recording_id: str | None = None) -> rr.RecordingStream:
    """A new Rerun recording stream of application id ``pathfollow`` (a fresh recording id
    unless given), with no sink yet."""
    rr = _import_rerun()
    return rr.RecordingStream("pathfollow", recording_id=recording_id or uuid.uuid4().hex,
                              send_properties=True)


def log_run(recording: rr.RecordingStream, data: Mapping[str, Any],
            scene: Scene | None = None) -> Scene:
    """Logs a whole log (read with :func:`pathfollow.log.read`) into ``recording`` (with
    ``scene``, default :func:`scene_from_log`); returns the :class:`Scene` (for the
    blueprint)."""
    steps = steps_from_log(data)
    scene = scene if scene is not None else scene_from_log(data, steps)
    samples = samples_from_log(data)
    if steps is None and samples is None:
        return scene
    starts = [x.time[0] for x in (steps, samples) if x is not None and len(x)]
    wall = bool(starts) and min(starts) >= WALL_CLOCK_AFTER
    writer = RerunScene(recording, scene, wall_clock=wall,
                        start=min(starts) if wall else 0.0)
    if steps is not None:
        writer.log_steps(steps)
    if samples is not None:
        writer.log_samples(samples)
    return scene


def open_rerun(
    scene: Scene,
    out: str | os.PathLike[str] | None = None,
    *,
    spawn: bool = False,
    serve: bool = False,
    web_port: int | None = None,
    grpc_port: int = 9876,
) -> tuple[rr.RecordingStream, str | None]:
    """A recording stream with the run's default blueprint (:func:`rerun_blueprint` of
    ``scene``), sent to the ``.rrd`` file ``out``, a spawned native viewer (``spawn``) and/or a
    web viewer served from this process (``serve``: the returned URL; keep the process
    running). Live: ``recording, url = open_rerun(scene, spawn=True)``, then
    ``RerunScene(recording, scene).log_steps(Steps.single(...))`` per camera frame."""
    rr = _import_rerun()
    if out is None and not spawn and not serve:
        raise ValueError("nowhere to send the recording: give out, spawn or serve")
    recording = recording_stream(scene.title)
    sinks: list[Any] = []
    if out is not None:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        sinks.append(rr.FileSink(os.fspath(out)))
    if spawn:
        recording.spawn(port=grpc_port, connect=False)
        # `/proxy` is the path every supported Rerun accepts (0.47 names it `/relay` and keeps
        # `/proxy` as an alias).
        sinks.append(rr.GrpcSink(f"rerun+http://127.0.0.1:{grpc_port}/proxy"))
    # Rerun 0.47 renamed the server sink (the old name warns).
    server_sink = getattr(rr, "RelayServerSink", None) or rr.GrpcServerSink
    server = server_sink(port=grpc_port) if serve else None
    if server is not None:
        sinks.append(server)
    recording.set_sinks(*sinks)
    recording.send_blueprint(rerun_blueprint(scene), make_active=True, make_default=True)
    url = None
    if server is not None:
        web_port = 9090 if web_port is None else web_port
        rr.serve_web_viewer(web_port=web_port, open_browser=False, connect_to=server.uri)
        url = (f"http://127.0.0.1:{web_port}/?url="
               + urllib.parse.quote(server.uri.replace("0.0.0.0", "127.0.0.1"), safe=""))
    return recording, url


def write_rerun(
    data: Mapping[str, Any],
    out: str | os.PathLike[str] | None = None,
    *,
    spawn: bool = False,
    serve: bool = False,
    web_port: int | None = None,
    grpc_port: int = 9876,
) -> str | None:
    """Sends a log already read with :func:`pathfollow.log.read` to Rerun with the default
    blueprint (see :func:`open_rerun` for the sinks); returns the web viewer's URL when
    serving."""
    if out is None and not spawn and not serve:
        raise ValueError("nowhere to send the recording: give out, spawn or serve")
    scene = scene_from_log(data, steps_from_log(data))
    recording, url = open_rerun(scene, out, spawn=spawn, serve=serve, web_port=web_port,
                                grpc_port=grpc_port)
    log_run(recording, data, scene)
    recording.flush()
    if url is None:
        recording.disconnect()
    return url


def to_rerun(
    log: str | os.PathLike[str],
    out: str | os.PathLike[str] | None = None,
    *,
    spawn: bool = False,
    serve: bool = False,
    web_port: int | None = None,
) -> str | None:
    """Converts the MCAP log at ``log`` into a Rerun recording with its default blueprint (see
    the module docs).

    ``out`` writes it to that ``.rrd`` file (open it with ``rerun out.rrd``; default, when
    neither ``spawn`` nor ``serve`` is given: ``<log>.rrd`` beside the log); ``spawn`` opens a
    native Rerun viewer; ``serve`` serves it to a web viewer from this process and returns the
    URL to open (keep the process running). A truncated or damaged log is converted as far as
    it is readable, with the :class:`~pathfollow.errors.LogWarning` of
    :func:`pathfollow.log.read` saying where it stopped. Needs the ``rerun`` extra.
    """
    from pathfollow._log_reader import read

    data = read(log)
    if out is None and not spawn and not serve:
        out = Path(log).with_suffix(".rrd")
    return write_rerun(data, out, spawn=spawn, serve=serve, web_port=web_port)


# ---------------------------------------------------------------------------------------------
# Foxglove


def _plot(title: str, paths: Sequence[tuple[str, str]]) -> dict[str, Any]:
    return {
        "paths": [{"value": value, "enabled": True, "timestampMethod": "receiveTime",
                   "label": label} for value, label in paths],
        "showXAxisLabels": True,
        "showYAxisLabels": True,
        "showLegend": True,
        "legendDisplay": "floating",
        "showPlotValuesInLegend": False,
        "isSynced": True,
        "xAxisVal": "timestamp",
        "sidebarDimension": 240,
        "foxglovePanelTitle": title,
    }


def foxglove_layout(scene: Scene | None = None, channels: int = 0) -> dict[str, Any]:
    """A Foxglove layout (the JSON object) for a log or a live stream with this logger's
    topics: a 3D panel of ``/scene/*`` (reference path, travelled path, arrows) and the
    swimmer frames (``/measured/transform``, ``/true/transform``) and poses drawn as arrows of
    the swimmer's length, looking at the reference path; plots of the errors, the field, the
    currents (the pairs', or with ``channels`` > 0 one series per channel of an N-coil rig,
    ``/sample/channels.currents[k]``); the controller status as state transitions."""
    scene = scene or Scene()
    centre, radius = scene.extent()
    length = scene.swimmer.length
    c = LOG_COLUMNS
    three_d = {
        "cameraState": {
            "distance": 4.0 * radius,
            "perspective": True,
            "phi": 60.0,
            "thetaOffset": 45.0,
            "target": [float(v) for v in centre],
            "targetOffset": [0.0, 0.0, 0.0],
            "targetOrientation": [0.0, 0.0, 0.0, 1.0],
            "fovy": 45.0,
            # The scene is centimetres wide: the default near plane (0.5 m) would clip it all.
            "near": 1e-4,
            "far": 10.0,
        },
        "followMode": "follow-none",
        "followTf": "world",
        "scene": {
            "transforms": {"showLabel": True, "labelSize": 0.2 * length, "axisScale": 0.5 * length,
                           "lineWidth": 0.5},
        },
        "transforms": {},
        "topics": {
            c.reference: {"visible": True},
            c.travelled_path: {"visible": True},
            c.arrows: {"visible": True},
            c.measured_pose: {"visible": True, "type": "arrow",
                                      "arrowScale": [length, 0.1 * length, 0.1 * length],
                                      "color": "#1f77b4"},
            c.true_pose: {"visible": True, "type": "arrow",
                                  "arrowScale": [length, 0.1 * length, 0.1 * length],
                                  "color": "#969696"},
        },
        "layers": {
            "grid": {
                "visible": True,
                "frameLocked": True,
                "label": "Grid (5 mm)",
                "instanceId": "grid",
                "layerId": "foxglove.Grid",
                "frameId": "world",
                "size": 0.1,
                "divisions": 20,
                "lineWidth": 1,
                "color": "#248eff80",
                "position": [float(centre[0]), float(centre[1]),
                             float(centre[2] - radius)],
                "rotation": [0, 0, 0],
                "order": 1,
            },
        },
        "publish": {"type": "point", "poseTopic": "/move_base_simple/goal",
                    "pointTopic": "/clicked_point", "poseEstimateTopic": "/initialpose",
                    "poseEstimateXDeviation": 0.5, "poseEstimateYDeviation": 0.5,
                    "poseEstimateThetaDeviation": 0.26179939},
        "imageMode": {},
        "foxglovePanelTitle": "3D: reference (red), travelled (blue), arrows",
    }
    f = FOXGLOVE_PATHS
    config = {
        "3D!pathfollow": three_d,
        "Plot!distance": _plot("d_y, d_z (m)", [(f["d_y"], "d_y (m)"), (f["d_z"], "d_z (m)")]),
        "Plot!angle": _plot("theta_de, theta_ie (rad)", [(f["theta_de"], "theta_de (rad)"),
                                                         (f["theta_ie"], "theta_ie (rad)")]),
        "Plot!field": _plot("field at the swimmer (T)",
                            [(f[f"field_{k}"], f"B_{k} (T)") for k in "xyz"]),
        "Plot!currents": _plot(
            "coil currents (A)",
            [(f"{CHANNELS_TOPIC}.currents[{k}]", f"I_{k} (A)") for k in range(channels)]
            if channels > 0 else [(f[f"current_{k}"], f"I_{k} (A)") for k in "xyz"]),
        "StateTransitions!status": {
            "paths": [{"value": f["status"], "timestampMethod": "receiveTime",
                       "label": "status"}],
            "isSynced": True,
            "foxglovePanelTitle": "controller status (code)",
        },
    }
    plots = {
        "first": {"first": "Plot!distance", "second": "Plot!angle", "direction": "column",
                  "splitPercentage": 50},
        "second": {
            "first": {"first": "Plot!field", "second": "Plot!currents", "direction": "column",
                      "splitPercentage": 50},
            "second": "StateTransitions!status",
            "direction": "column",
            "splitPercentage": 75,
        },
        "direction": "column",
        "splitPercentage": 40,
    }
    return {
        "configById": config,
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": {"speed": 1.0},
        "layout": {"first": "3D!pathfollow", "second": plots, "direction": "row",
                   "splitPercentage": 60},
    }


def write_foxglove_layout(data: Mapping[str, Any], out: str | os.PathLike[str]) -> Path:
    """Writes :func:`foxglove_layout` for a log read with :func:`pathfollow.log.read` (its
    reference path and swimmer set the camera and the scales) to ``out``."""
    target = Path(out)
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(json.dumps(foxglove_layout(scene_from_log(data), channel_count(data)),
                                 indent=2) + "\n")
    return target


# ---------------------------------------------------------------------------------------------
# The replay command's viewer outputs (``pathfollow replay LOG --rerun ... --foxglove-layout``)


def replay_outputs(
    data: Mapping[str, Any],
    log: Path,
    *,
    rerun: str | None = None,
    spawn: bool = False,
    serve: bool = False,
    foxglove: str | None = None,
) -> tuple[list[str], str | None]:
    """What ``pathfollow replay`` writes for the viewers: the Rerun recording (``rerun`` is its
    path, ``""`` for ``<log>.rrd`` beside the log, None for none unless ``spawn``/``serve``)
    and the Foxglove layout (``foxglove``: a path, ``""`` for ``<log>.foxglove.json``). Returns
    the lines saying what was written and the web viewer's URL when serving. Errors (no
    rerun-sdk, a port in use) are :class:`~pathfollow.errors.PathFollowError`."""
    from pathfollow.errors import PathFollowError

    written: list[str] = []
    url = None
    steps = steps_from_log(data)
    extent = "no control steps" if steps is None else (
        f"{len(steps)} control steps, t = {steps.time[0]:.2f} to {steps.time[-1]:.2f} s")
    if not getattr(data, "complete", True):
        extent += "; the log is incomplete, converted as far as it is readable"
    if rerun is not None or spawn or serve:
        out = None if rerun is None else (Path(rerun) if rerun else log.with_suffix(".rrd"))
        try:
            url = write_rerun(data, out, spawn=spawn, serve=serve)
        except ImportError as e:
            raise PathFollowError(str(e)) from e
        except RuntimeError as e:  # e.g. the viewer's port is taken
            raise PathFollowError(f"Rerun: {e}") from e
        if out is not None:
            written.append(f"{out} (Rerun recording: {extent}; open it with: rerun {out})")
        if spawn:
            written.append(f"a Rerun viewer ({extent})")
    if foxglove is not None:
        target = Path(foxglove) if foxglove else log.with_suffix(".foxglove.json")
        write_foxglove_layout(data, target)
        written.append(f"{target} (Foxglove layout: Layouts > Import from file, then open {log})")
    return written, url


__all__ = [
    "COLORS",
    "LOG_COLUMNS",
    "LogColumns",
    "RerunScene",
    "Samples",
    "Scene",
    "Steps",
    "SwimmerShape",
    "foxglove_layout",
    "log_run",
    "open_rerun",
    "recording_stream",
    "replay_outputs",
    "rerun_blueprint",
    "channel_count",
    "samples_from_log",
    "scene_from_log",
    "steps_from_log",
    "to_rerun",
    "write_foxglove_layout",
    "write_rerun",
]
