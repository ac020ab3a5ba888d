"""pathfollow: closed-loop 3D path following of nonholonomic robots.

The chained-form controller of "Chained formulation of 3D path following for nonholonomic
autonomous robots in a Serret-Frenet frame", implemented in Rust (``pathfollow-core``) and
exposed here. All quantities are SI: m, s, rad, T, A.

- Paths: :class:`Helix`, :class:`InclinedSinusoid`, :class:`Line`, :class:`Spline` (all
  :class:`Path`), with ``frame(s) -> Frame``, ``project(point, s_hint=None) -> float``,
  ``closest_point(point, s_hint=None) -> Projection`` and ``sample(s) -> (N, 3)``.
- Control: :class:`Gains`, :class:`Pose`, :class:`ErrorState`,
  :class:`Controller` with ``step(pose) -> Field`` and ``error(pose) -> ErrorState``.
- :mod:`pathfollow.chained`: the pure functions of the chained form.
- Simulation: :func:`simulate` (``pathfollow.experiments.helix()``, ...) returns a
  :class:`SimResult` with numpy arrays and ``table()``; :func:`simulate_many` runs many in
  parallel; :class:`Swimmer`, :class:`CoilSystem`, :class:`StereoCamera` are the lab;
  :class:`CoilCalibration` fits the coils' model to a gaussmeter sweep;
  ``CoilSystem.eight_coil()`` and ``CoilSystem.from_mpem(path)`` (a calibration of ETH's
  ``mag_manip``, read by :mod:`pathfollow.mpem`) are rigs of N coils with their bounded
  current allocation (``CoilSystem.allocate``); ``CoilSystem.from_maps(path)`` fits a
  multipole model to measured field-per-ampere maps (:mod:`pathfollow.coil_maps`), and
  ``to_maps`` / ``to_mpem`` export any rig's;
  :class:`Disturbances` the lab's disturbances (``"ideal"``, ``"beaker"``).
- :mod:`pathfollow.lab`: the real-time lab loop (camera to coils, watchdog) and the virtual lab.
- :mod:`pathfollow.vision` (the ``vision`` extra, OpenCV; imported on its own): calibrated stereo
  cameras, the swimmer detector (frames to a :class:`Pose` with its covariance), a renderer of
  synthetic frames, and pose sources with pixels in them (two videos, the virtual lab).
- Sweeps and tuning: :func:`sweep` runs many experiments on any
  ``concurrent.futures.Executor`` (process pool, Dask, MPI; Ray through :class:`RayExecutor`)
  into a :class:`SweepResult` table, resumable from a SQLite or Parquet file
  (:mod:`pathfollow.sweep`); :func:`tune` tunes gains over seeded ensembles with Optuna
  (``pathfollow[tune]``, :mod:`pathfollow.tune`).
- Ensembles: :func:`study` runs seeded runs of an experiment over a grid of its variants into
  a :class:`Study` (``results``, ``table()``: Table I with 95 % intervals, ``plot()``).
- Logging: :class:`Logger` writes an MCAP log of a camera loop (Foxglove/Rerun);
  :func:`pathfollow.log.read` reads one back into numpy arrays,
  :func:`pathfollow.log.to_rerun` makes a Rerun recording of it; :mod:`pathfollow.viewers`:
  the Rerun scene and blueprint, the Foxglove layout (also for a live stream).
- :mod:`pathfollow.plots` (needs matplotlib, imported on first use): the paper's figures
  from a simulation or a log; :mod:`pathfollow.table`: the error table of Table I.
- :mod:`pathfollow.analysis`: the camera loop's linear analysis (closed-loop poles, damping, gain
  and delay margins with the camera's period and latency and the slip observer).
- :mod:`pathfollow.baselines`: 3D guidance laws to compare with (carrot pursuit, integral LOS,
  a guiding vector field), each giving the desired swimmer axis.
- :mod:`pathfollow.hydro`: the resistance matrix of a body from its geometry (Stokes flow).
- :mod:`pathfollow.errors`: every error is a :class:`~pathfollow.errors.PathFollowError`.
- :mod:`pathfollow.names`: the column names used everywhere (``docs/names.md``) and
  :class:`Status`, the status of a control step.
"""

from pathfollow import (
    analysis,
    baselines,
    chained,
    coil_maps,
    errors,
    experiments,
    hydro,
    log,
    mpem,
    names,
    table,
    viewers,
)
from pathfollow._pathfollow import (
    CoilCalibration,
    CoilCalibrationGrid,
    CoilSystem,
    Controller,
    Disturbances,
    ErrorState,
    Experiment,
    Field,
    FieldBatch,
    Frame,
    Gains,
    Helix,
    InclinedSinusoid,
    Line,
    Logger,
    Path,
    Pose,
    Projection,
    SimResult,
    Simulation,
    Spline,
    StereoCamera,
    Swimmer,
    __version__,
)
from pathfollow.names import Status
from pathfollow.simulation import simulate, simulate_many
from pathfollow.sweep import RayExecutor, SweepResult, sweep
from pathfollow.study import Study, study
from pathfollow.tune import TuneResult, tune
from pathfollow.errors import (
    DomainError,
    InputError,
    LogError,
    LogWarning,
    PathEndError,
    PathFollowError,
    PhysicsWarning,
)

__all__ = [
    "CoilCalibration",
    "CoilCalibrationGrid",
    "CoilSystem",
    "Controller",
    "Disturbances",
    "DomainError",
    "ErrorState",
    "Experiment",
    "Field",
    "FieldBatch",
    "Frame",
    "Gains",
    "Helix",
    "InclinedSinusoid",
    "InputError",
    "Line",
    "LogError",
    "LogWarning",
    "Logger",
    "Path",
    "PathEndError",
    "PathFollowError",
    "PhysicsWarning",
    "Pose",
    "Projection",
    "RayExecutor",
    "SimResult",
    "Simulation",
    "Spline",
    "Status",
    "StereoCamera",
    "Study",
    "Swimmer",
    "SweepResult",
    "TuneResult",
    "__version__",
    "analysis",
    "baselines",
    "chained",
    "errors",
    "experiments",
    "log",
    "names",
    "plots",
    "simulate",
    "simulate_many",
    "study",
    "sweep",
    "table",
    "tune",
    "viewers",
]


def __getattr__(name: str) -> object:
    # `pathfollow.plots` without importing matplotlib (or the module) with the package.
    if name == "plots":
        import importlib

        return importlib.import_module("pathfollow.plots")
    raise AttributeError(f"module 'pathfollow' has no attribute {name!r}")
