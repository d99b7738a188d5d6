"""Parameter sweeps: a grid over scenario keys, run in parallel, resumable.

A scenario's ``[sweep]`` table defines the grid::

    [sweep]
    "controller.gain" = [10, 30, 50]
    "plant.parameters.wind_mean" = {start = -3, stop = 3, step = 0.5}
    seeds = [1, 2]                       # optional: run.seed values
    fit = {x = "detection_gain", y = "detection_height"}   # optional: y = a x + b
    timeseries = false                   # optional: also keep each run's timeseries.csv

The runs are the Cartesian product in the order the keys are written (the
last key varies fastest).  Each run is independent and deterministic, so the
same grid gives the same ``sweep.csv`` whether it runs in one process, in a
pool of ``--jobs`` processes or on a Dask cluster (``--scheduler``).  Every run
writes ``runs/<id>/summary.json`` atomically when it finishes; a sweep that is
started again skips the runs whose summary exists (and whose settings match),
so an interrupted sweep resumes without redoing finished work.  A run that
fails is recorded with its error and does not stop the others.

Before the first run every grid point is validated, and every bad point is
reported at once.  The output folder is locked while the sweep runs.  On an
interrupt (SIGINT, SIGTERM or SIGHUP) the workers are stopped and ``sweep.csv``
is written with every run that finished; a second interrupt ends at once.  A
resume reruns the points whose summary cannot be read (with a warning) and,
with ``retry_failed``, the points that failed.

The package is cut as the sweep is: :mod:`.plan` (the grid read and checked, one point run, the
table's columns and units), :mod:`.folder` (the folder, its lock, the finished points read back,
the sweep run in it), :mod:`.pool` (local worker processes) and :mod:`.cluster` (Dask).
"""

from ..fitting import linear_fit
from .cluster import _run_dask
from .folder import (
    MANIFEST,
    MAX_SUMMARY_BYTES,
    MAX_SUMMARY_DEPTH,
    MAX_TIMESERIES_BYTES,
    SWEEP_FILES,
    check_sweep_folder,
    fit_rows,
    manifest,
    run_sweep,
    run_timeseries,
    write_table,
)
from .plan import (
    BOOL_FIELDS,
    FIELD_SIGNALS,
    MESSAGE_FIELDS,
    NUMERIC_FIELDS,
    SUMMARY_FIELDS,
    TAIL_ORDER,
    RunSpec,
    SweepError,
    SweepPlan,
    _row,
    check_points,
    key_units,
    parse_sweep,
    plan_sweep,
    ratio_unit,
    run_one,
    table_units,
)

__all__ = [
    "BOOL_FIELDS",
    "FIELD_SIGNALS",
    "MANIFEST",
    "MAX_SUMMARY_BYTES",
    "MAX_SUMMARY_DEPTH",
    "MAX_TIMESERIES_BYTES",
    "MESSAGE_FIELDS",
    "NUMERIC_FIELDS",
    "SUMMARY_FIELDS",
    "SWEEP_FILES",
    "TAIL_ORDER",
    "RunSpec",
    "SweepError",
    "SweepPlan",
    "_row",
    "_run_dask",
    "check_points",
    "check_sweep_folder",
    "fit_rows",
    "key_units",
    "linear_fit",
    "manifest",
    "parse_sweep",
    "plan_sweep",
    "ratio_unit",
    "run_one",
    "run_sweep",
    "run_timeseries",
    "table_units",
    "write_table",
]
