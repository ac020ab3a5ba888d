"""The MCAP log reader behind :func:`pathfollow.log.read` (see :mod:`pathfollow.log`): below
both :mod:`pathfollow.log` and :mod:`pathfollow.viewers`, which read logs with it."""

from __future__ import annotations

import json
import os
import warnings
from typing import Any, NamedTuple

from pathfollow._pathfollow import read_log
from pathfollow.errors import LogWarning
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
