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
from collections.abc import Mapping

import numpy as np

from pathfollow._log_reader import CONFIG_ATTACHMENT, RUN_METADATA, Attachment, LogData, read
from pathfollow._pathfollow import Logger
from pathfollow.errors import InputError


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
