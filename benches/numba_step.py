"""The control step against its numba port (``benches/baseline/numba_controller.py``).

    .venv/bin/python benches/numba_step.py [--frames 20000] [--repeat 7]
    .venv/bin/python benches/numba_step.py --only numba_loop --frames N     # for callgrind

Poses, controllers and timing: ``benches/harness.py`` (the median of ``--repeat`` passes, the
state reset before each). Figures, in ns per pose:

- ``numba loop``: every pose in one jitted call (``step_many`` of the port), the fastest a
  numba user gets;
- ``numba per frame``: the jitted step called once per pose from Python (a camera loop);
- ``Controller.step``: the core's step per pose from Python, poses prebuilt;
- ``Controller.step_many``: every pose in one call (the loop in the core, the GIL released),
  including the conversion of the columns and the building of the ``FieldBatch``.

``--only NAME`` runs one of them once over ``--frames`` poses (after one warm-up pass over 100
poses, so that numba has compiled or loaded its cache), for instruction counts: run it under
``valgrind --tool=callgrind`` for two frame counts, once beforehand so that numba's cache is
written (a compiling run costs ~6 G instructions more), with ``OPENBLAS_NUM_THREADS=1
PYTHONHASHSEED=0``; the difference of the totals divided by the difference of the counts is the
instructions per pose (``benches/README.md``). The poses built are the same 20,000 (or
``--frames``, if more) in both runs.
"""

from __future__ import annotations

from baseline.numba_controller import NumbaController
from harness import bench, header, ns_per_call, parser, report

RUNS = {
    "numba_loop": "numba, jitted loop over the poses",
    "numba_frame": "numba, jitted step per frame",
    "core_step": "Controller.step per frame",
    "core_batch": "Controller.step_many",
}


def main() -> None:
    p = parser(__doc__)
    p.add_argument("--only", choices=list(RUNS), help="run only this, once, for instruction counts")
    args = p.parse_args()
    # The same 20,000 poses (at least) whatever --frames is: building them is Python work that
    # would otherwise differ between the two runs of an instruction count.
    b = bench(max(args.frames, 20000))
    raw, poses, core = b.raw, b.poses, b.core
    positions, axes, times = b.positions, b.axes, b.times
    jitted = NumbaController(b.baseline)

    def numba_loop(n: int) -> int:
        jitted.reset()
        jitted.step_many(positions[:n], axes[:n], times[:n])
        return n

    def numba_frame(n: int) -> int:
        jitted.reset()
        step = jitted.step
        for position, axis, t in raw[:n]:
            step(position, axis, t)
        return n

    def core_step(n: int) -> int:
        core.reset()
        step = core.step
        for pose in poses[:n]:
            step(pose)
        return n

    def core_batch(n: int) -> int:
        core.reset()
        core.step_many(positions[:n], axes[:n], times[:n])
        return n

    runs = {"numba_loop": numba_loop, "numba_frame": numba_frame, "core_step": core_step, "core_batch": core_batch}
    for run in runs.values():
        run(100)  # numba compiles (or loads its cache) here
    if args.only:
        runs[args.only](args.frames)
        return
    n = args.frames
    figures = {RUNS[name]: ns_per_call(lambda run=run: run(n), args.repeat) for name, run in runs.items()}
    print(header(n, args.repeat))
    report(figures)
    ns = {name: figures[RUNS[name]].median for name in RUNS}
    print(f"  Controller.step_many against numba (jitted loop):       {ns['numba_loop'] / ns['core_batch']:5.2f}x faster")
    print(f"  Controller.step against numba (jitted step per frame):  {ns['numba_frame'] / ns['core_step']:5.2f}x faster")


if __name__ == "__main__":
    main()
