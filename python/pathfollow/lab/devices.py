"""The device interfaces of the lab loop: what :func:`pathfollow.lab.run` needs of a camera and
of the coil amplifiers. Any object with these methods works (they are protocols, nothing to
inherit); :class:`pathfollow.lab.VirtualLab` is both.

Times are seconds of the camera's clock: ``PoseSource.now()`` reads it, and each pose's ``time``
is its capture time on it (``time.monotonic()`` is a good clock for a camera of your own).
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from pathfollow._pathfollow import CoilSystem, Pose


@runtime_checkable
class PoseSource(Protocol):
    """A camera, tracker process or replay."""

    def read(self, timeout: float = 0.1) -> Pose | None:
        """The next pose (its ``time`` the capture time, s), waiting at most ``timeout`` (s);
        ``None`` when none came in time."""
        ...

    def now(self) -> float:
        """The time (s) now on the clock of the poses' timestamps."""
        ...


@runtime_checkable
class CoilDriver(Protocol):
    """The coil amplifiers: of three Helmholtz pairs (x, y, z), or of the channels of an N-coil
    rig when ``system`` is one (:meth:`pathfollow.CoilSystem.eight_coil`)."""

    @property
    def system(self) -> CoilSystem:
        """The coils' model: field per ampere and the drivers' current and voltage limits
        (:class:`pathfollow.CoilSystem`)."""
        ...

    def apply(self, currents: NDArray[np.float64]) -> None:
        """Sets the currents (A, shape (3,), or ``(system.channels,)`` for a rig). Called from
        the coil loop's thread at its rate: return quickly; raise to stop the run."""
        ...

    def zero(self) -> None:
        """Sets every current to zero."""
        ...

    # Optional, not part of the protocol check: ``measured_currents()`` (A, shape (3,)) and
    # ``measured_voltages()`` (V, shape (3,)), what the amplifiers read back; ``run`` logs them
    # every second on ``/lab/timing``. ``calibration``: a ``CoilCalibration`` or
    # ``CoilCalibrationGrid`` the currents are computed with.


__all__ = ["CoilDriver", "PoseSource"]
