"""Runs, resumes, sweeps, ``collect`` and calibrations as functions."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Union

from . import _gkdem
from ._overrides import Overrides, as_list
from ._progress import Progress, callback
from ._results import Run
from ._scene import PathLike, Scene, as_scene, command_line


def run(
    scene: Union[Scene, PathLike, None] = None,
    overrides: Overrides = None,
    out: Optional[PathLike] = None,
    backend: str = "auto",
    precision: str = "auto",
    checkpoint_every: Optional[int] = None,
    max_memory_gib: Optional[float] = None,
    progress: Progress = None,
) -> Run:
    """Run a scene (a :class:`Scene`, a scene file, or ``None`` for the
    embedded default) with ``overrides``; see :meth:`Scene.run`."""
    from ._scene import default_scene

    sc = default_scene(overrides) if scene is None else as_scene(scene, overrides)
    return sc.run(out, backend, precision, checkpoint_every, max_memory_gib, progress)


def resume(
    folder: Union[Run, PathLike],
    backend: str = "auto",
    precision: str = "auto",
    overrides: Overrides = None,
    max_memory_gib: Optional[float] = None,
    progress: Progress = None,
) -> Run:
    """Continue an interrupted run from its checkpoint (``gkdem resume``).
    ``overrides`` may change only what ``gkdem resume --set`` allows (the
    end of the run, sampling, snapshots). Returns the run folder. A folder
    without a checkpoint raises :class:`gkdem.UsageError`, as ``gkdem
    resume`` exits 2; a lab run that had finished is returned as it is."""
    path = folder.path if isinstance(folder, Run) else Path(folder)
    sets = as_list(overrides)
    line = command_line("resume", os.fspath(path), "--backend", backend, "--precision", precision,
                        *[x for o in sets for x in ("--set", o)])
    _gkdem.resume_run(os.fspath(path), backend, precision, sets, max_memory_gib, callback(progress), line)
    return Run(path)


def read_results(folder: PathLike) -> Any:
    """A sweep folder's ``results.csv`` as a pandas DataFrame (one row per
    variant: its values, status, peak or index, run folder)."""
    try:
        import pandas as pd
    except ImportError:
        raise ImportError("sweep results as a DataFrame need pandas: pip install pandas") from None
    p = Path(folder) / "results.csv"
    # The file's numbers bit for bit: pandas 3's default parser is exact,
    # earlier ones need float_precision="round_trip".
    if int(pd.__version__.split(".")[0]) >= 3:
        return pd.read_csv(p)
    return pd.read_csv(p, float_precision="round_trip")


def sweep(
    file: PathLike,
    out: Optional[PathLike] = None,
    overrides: Overrides = None,
    backend: str = "auto",
    precision: str = "auto",
    max_memory_gib: Optional[float] = None,
    checkpoint_every: Optional[int] = None,
    slurm: Optional[Mapping[str, Any]] = None,
) -> Any:
    """Run a sweep file (``gkdem sweep``): every variant not yet finished,
    on this machine's cores, or with ``slurm={...}`` (keys ``partition``,
    ``time``, ``cpus_per_task``, ``gpus_per_task``, ``mem``,
    ``sbatch_args``; ``{}`` for the defaults) as one Slurm job array,
    waited for. Returns :func:`read_results` of its folder."""
    sets = as_list(overrides)
    out_s = None if out is None else os.fspath(out)
    line = command_line("sweep", os.fspath(file), *(["--out", out_s] if out_s else []),
                        *[x for o in sets for x in ("--set", o)])
    folder = _gkdem.sweep(os.fspath(file), out_s, sets, backend, precision, max_memory_gib,
                          checkpoint_every, None if slurm is None else dict(slurm), False, line)
    return read_results(folder)


def sweep_plan(file: PathLike, out: Optional[PathLike] = None, overrides: Overrides = None,
               slurm: Optional[Mapping[str, Any]] = None) -> str:
    """What ``gkdem sweep --dry-run`` prints: the variants (and the Slurm
    script with ``slurm``), nothing run."""
    return _gkdem.sweep(os.fspath(file), None if out is None else os.fspath(out), as_list(overrides),
                        "auto", "auto", None, None, None if slurm is None else dict(slurm), True, [])


def collect(folder: PathLike) -> Any:
    """``gkdem collect``: rewrite a sweep's results.csv, results.md and
    overlay from its finished variants; returns :func:`read_results`."""
    _gkdem.collect(os.fspath(folder))
    return read_results(folder)


class Calibration:
    """A calibration folder: ``calibration.json`` as :attr:`report`, the
    best parameters, the spread and every evaluation."""

    def __init__(self, folder: PathLike) -> None:
        self.path = Path(folder)
        self.report: Dict[str, Any] = json.loads((self.path / "calibration.json").read_text())

    @property
    def best(self) -> Dict[str, float]:
        """The best run's parameters, by scene key, in SI units."""
        keys = [p["key"] for p in self.report["parameters"]]
        return dict(zip(keys, self.report["best"]["parameters"]))

    @property
    def best_run(self) -> Run:
        """The best run's folder."""
        return Run(self.path / self.report["best"]["run"])

    @property
    def spread(self) -> Dict[str, Any]:
        """The parameter spread, stated as what it is (an ensemble
        estimate, not a sampled posterior)."""
        return self.report["spread"]

    def evaluations(self) -> Any:
        """Every run: generation, run folder, objective and parameters (a
        DataFrame, one column per parameter key)."""
        import pandas as pd

        keys = [p["key"] for p in self.report["parameters"]]
        rows = [
            dict(generation=e["generation"], run=e["run"], objective=e["objective"], **dict(zip(keys, e["parameters"])))
            for e in self.report["evaluations"]
        ]
        return pd.DataFrame(rows)

    def __repr__(self) -> str:
        return f"gkdem.Calibration({os.fspath(self.path)!r}: {self.report['runs']} runs, {self.report['state']})"


def calibrate(
    file: PathLike,
    out: Optional[PathLike] = None,
    backend: str = "auto",
    precision: str = "auto",
    max_memory_gib: Optional[float] = None,
    checkpoint_every: Optional[int] = None,
    slurm: Optional[Mapping[str, Any]] = None,
) -> Calibration:
    """``gkdem calibrate``: fit the file's parameters (resuming where an
    earlier call stopped); returns the :class:`Calibration`."""
    out_s = None if out is None else os.fspath(out)
    line = command_line("calibrate", os.fspath(file), *(["--out", out_s] if out_s else []))
    folder = _gkdem.calibrate(os.fspath(file), out_s, backend, precision, max_memory_gib, checkpoint_every,
                              None if slurm is None else dict(slurm), False, line)
    return Calibration(folder)


def check_calibration(file: PathLike) -> str:
    """``gkdem calibrate --check``: the file's name if it is valid (raises
    :class:`gkdem.SceneError` otherwise); runs nothing."""
    return _gkdem.calibrate(os.fspath(file), None, "auto", "auto", None, None, None, True, [])
