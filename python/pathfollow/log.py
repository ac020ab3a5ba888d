"""MCAP logs of runs: write them with :class:`Logger` (or ``simulate(..., log="run.mcap")``),
read them back with :func:`read`, whose columns carry the names of ``SimResult.control`` (see
:mod:`pathfollow.names` and ``docs/names.md``; the message paths below are what Foxglove shows).

A log opens in Foxglove and Rerun (Foxglove schemas in protobuf) and in any MCAP reader. Its
topics (see the core's ``log`` module for the full table):

- ``/control`` (``pathfollow.ControlStep``, per control step): the measured and true pose, the
  error state ``error.s, error.d_y, error.theta_de, error.d_z, error.theta_ie`` (m, rad), the
  chained state ``chained.x1..x5`` and inputs ``inputs.u1..u3``, ``omega_y``, ``omega_z``
  (rad/s), ``desired_axis.*`` (the commanded axis), ``field.*`` (T), ``status`` (a code,
  named in the channel metadata);
- ``/measured/pose``, ``/true/pose`` (``foxglove.PoseInFrame``) and ``/measured/transform``,
  ``/true/transform`` (``foxglove.FrameTransform``, ``world`` -> ``swimmer`` /
  ``swimmer_true``), per control step;
- ``/sample`` (``pathfollow.Sample``, the fast loop decimated to 100 Hz): true pose, field (T),
  coil currents (A), saturation flags;
- ``/sample/channels`` (``pathfollow.ChannelSample``, with ``/sample``, only a run on an N-coil
  rig): the rig's currents (A, columns ``currents.0`` ... one per channel) and what the
  allocation gave up (``given_up_magnitude``, ``given_up_gradient``); ``/sample`` then has zero
  pair currents;
- ``/scene/reference_path``, ``/scene/travelled_path``, ``/scene/arrows``
  (``foxglove.SceneUpdate``).

Crash safety: the file is flushed every ``flush_interval`` (1 s) of data time, so a killed
process leaves a file that streaming readers (``mcap.reader.NonSeekingReader``, :func:`read`)
read up to the last flush: less than one interval is lost.
"""

from __future__ import annotations

import json
import os
import warnings
from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np

from pathfollow._pathfollow import Logger, read_log
from pathfollow.errors import InputError, LogWarning
from pathfollow.names import Columns, log_columns

#: Name of the metadata record holding the run's key/values.
RUN_METADATA = "pathfollow.run"
#: Name of the attachment holding the run's JSON configuration.
CONFIG_ATTACHMENT = "config.json"


class Attachment(NamedTuple):
    """An attachment of a log (e.g. the run's ``config.json``)."""

    name: str
    media_type: str
    log_time_ns: int
    data: bytes


class LogData(dict[str, Columns]):
    """What :func:`read` recovered from a log: a dict ``topic -> {column: array}``.

    Each topic's columns start with ``time`` (s, float64, the MCAP log time) and
    ``log_time_ns`` (the exact nanoseconds, uint64), then every numeric field (NaN where a
    message lacks the sub-message, booleans 0/1). pathfollow's own topics use the names of
    ``SimResult`` (:mod:`pathfollow.names`): ``/control`` as ``SimResult.control``
    (``measured_x``, ``true_x``, ``d_y``, ``x1``, ``u1``, ``command_axis_x``, ``field_x``,
    ``status`` as names and ``status_code``), ``/sample`` as ``SimResult.physics`` (``x``,
    ``axis_x``, ``field_x``, ``current_x``, ``saturated_x``); their former names, the dotted
    protobuf paths (``error.d_y``, ``truth.position.x``), still work for one release
    (``DeprecationWarning``). Foxglove topics keep their schema's paths (``pose.position.x``,
    ``translation.x``); a ``foxglove.SceneUpdate`` topic has one row per point of its line
    strips (``x``, ``y``, ``z``, m). Each topic's dict is a :class:`pathfollow.names.Columns`.

    Besides the topics: ``schemas``, ``message_counts`` and ``channel_metadata`` (e.g. the
    status names ``status.<code>`` of ``/control``) per topic, ``metadata`` (records by
    name; the run's is :data:`RUN_METADATA`, also as :attr:`run`), ``attachments``,
    ``warnings`` (one text per gap or damaged record of a damaged or truncated file),
    ``complete`` (the writer finished: the file has its summary and footer), ``valid_bytes`` and
    ``path``.
    """

    schemas: dict[str, str]
    message_counts: dict[str, int]
    channel_metadata: dict[str, dict[str, str]]
    metadata: dict[str, dict[str, str]]
    attachments: list[Attachment]
    warnings: list[str]
    complete: bool
    valid_bytes: int
    path: str

    @property
    def run(self) -> dict[str, str]:
        """The run's key/values (the :data:`RUN_METADATA` record), empty if absent."""
        return self.metadata.get(RUN_METADATA, {})

    def attachment(self, name: str) -> Attachment | None:
        """The first attachment called ``name``, or ``None``."""
        return next((a for a in self.attachments if a.name == name), None)

    def config(self) -> Any:
        """The run's configuration (the ``config.json`` attachment, parsed), or ``None``."""
        attachment = self.attachment(CONFIG_ATTACHMENT)
        return None if attachment is None else json.loads(attachment.data)


def read(path: str | os.PathLike[str]) -> LogData:
    """Reads the log at ``path`` into numpy arrays per topic (see :class:`LogData`).

    A damaged file loses only its damaged chunks: with an intact summary the chunks are read
    through its index, otherwise record by record, resuming at the next valid chunk after
    damage; a truncated file (e.g. of a killed process) is read up to its last whole chunk. Each
    gap gives a :class:`~pathfollow.errors.LogWarning` with its byte ``offset``,
    ``end_offset`` and the ``time_range`` (s) of the messages lost. A file that is not MCAP, or cannot be read, raises
    :class:`~pathfollow.errors.LogError`.
    """
    raw = read_log(path)
    data = LogData()
    data.schemas = {}
    data.message_counts = {}
    for topic, (schema, count, columns) in raw["topics"].items():
        data[topic] = log_columns(schema, columns)
        data.schemas[topic] = schema
        data.message_counts[topic] = count
    data.channel_metadata = raw.get("channel_metadata", {})
    data.metadata = raw["metadata"]
    data.attachments = [Attachment(*a) for a in raw["attachments"]]
    data.warnings = [text for *_, text in raw["warnings"]]
    data.complete = raw["complete"]
    data.valid_bytes = raw["valid_bytes"]
    data.path = os.fspath(path)
    for offset, end_offset, lost_from_ns, lost_to_ns, text in raw["warnings"]:
        warning = LogWarning(f"{data.path}: {text}")
        warning.offset = offset
        warning.end_offset = end_offset
        if lost_from_ns is not None or lost_to_ns is not None:
            warning.time_range = (
                None if lost_from_ns is None else lost_from_ns * 1e-9,
                None if lost_to_ns is None else lost_to_ns * 1e-9,
            )
        warnings.warn(warning, stacklevel=2)
    return data


def to_rerun(
    path: str | os.PathLike[str],
    out: str | os.PathLike[str] | None = None,
    *,
    spawn: bool = False,
    serve: bool = False,
    web_port: int | None = None,
) -> str | None:
    """Converts the log at ``path`` into a Rerun recording that opens on the experiment (3D
    view, plots, the run's table; see :mod:`pathfollow.viewers`): to the ``.rrd`` file ``out``
    (default ``<log>.rrd`` when neither ``spawn`` nor ``serve`` is given), a spawned native
    viewer, or a web viewer served from this process (returns its URL). A damaged log converts
    as far as :func:`read` can read it, with its :class:`~pathfollow.errors.LogWarning`. Needs
    the ``rerun`` extra (``pip install 'pathfollow[rerun]'``)."""
    from pathfollow.viewers import to_rerun as convert

    return convert(path, out, spawn=spawn, serve=serve, web_port=web_port)


def _json_value(value: object) -> object:
    """``json.dumps`` fallback: numpy arrays and scalars as lists and numbers, paths as text."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def _flatten(prefix: str, value: object, into: dict[str, str]) -> None:
    if isinstance(value, Mapping):
        for key, item in value.items():
            _flatten(f"{prefix}.{key}" if prefix else str(key), item, into)
    elif isinstance(value, str):
        into[prefix] = value
    else:
        into[prefix] = json.dumps(value, default=_json_value)


def _run_info(
    config: Mapping[str, object] | str | None, metadata: Mapping[str, object] | None
) -> tuple[str | None, dict[str, str]]:
    """The JSON text of ``config`` and the metadata key/values: ``config`` flattened to dotted
    keys, then ``metadata`` (which wins on equal keys). Called by ``Logger``."""
    pairs: dict[str, str] = {}
    text: str | None = None
    if config is not None:
        try:
            if isinstance(config, str):
                parsed = json.loads(config)
                text = config
            elif isinstance(config, Mapping):
                text = json.dumps(config, default=_json_value, allow_nan=False)
                parsed = json.loads(text)
            else:
                raise TypeError(
                    f"config must be a mapping or JSON text, not {type(config).__name__}"
                )
        except (TypeError, ValueError) as e:
            error = InputError(f"config is not valid JSON (NaN and infinity are not): {e}")
            error.quantity = "config"
            raise error from e
        _flatten("" if isinstance(parsed, Mapping) else "config", parsed, pairs)
    if metadata is not None:
        if not isinstance(metadata, Mapping):
            error = InputError(f"metadata must be a mapping, not {type(metadata).__name__}")
            error.quantity = "metadata"
            raise error
        for key, value in metadata.items():
            pairs[str(key)] = value if isinstance(value, str) else json.dumps(
                value, default=_json_value
            )
    return text, pairs


__all__ = [
    "Attachment", "CONFIG_ATTACHMENT", "LogData", "Logger", "RUN_METADATA", "read", "to_rerun",
]
