"""gkdem from Python: scenes, runs, run folders, sweeps and calibrations of
the discrete element simulator for asphalt fracture, with results as NumPy
arrays and pandas DataFrames. Everything calls the same Rust library as the
``gkdem`` command line: a run from here writes the same folder, bit for bit.

>>> import gkdem
>>> run = gkdem.run()                      # the embedded small notched specimen
>>> run.summary["peak_stress_pa"]
>>> df = run.samples_frame()                # stress–strain samples
"""

from ._errors import (
    GkdemError,
    GkdemIOError,
    OutputError,
    RunError,
    RunInterrupted,
    SceneError,
    UsageError,
)
from ._gkdem import __version__, machine, set_cache_dir, set_threads, source_commit, threads
from ._scene import Scene, default_scene, from_toml, load
from ._results import Run, Snapshot, read_csv
from ._api import (
    Calibration,
    calibrate,
    check_calibration,
    collect,
    read_results,
    resume,
    run,
    sweep,
    sweep_plan,
)

open_run = Run

__all__ = [
    "Calibration",
    "GkdemError",
    "GkdemIOError",
    "OutputError",
    "Run",
    "RunError",
    "RunInterrupted",
    "Scene",
    "SceneError",
    "Snapshot",
    "UsageError",
    "__version__",
    "calibrate",
    "check_calibration",
    "collect",
    "default_scene",
    "from_toml",
    "load",
    "machine",
    "open_run",
    "read_csv",
    "read_results",
    "resume",
    "run",
    "set_cache_dir",
    "set_threads",
    "source_commit",
    "sweep",
    "sweep_plan",
    "threads",
]
