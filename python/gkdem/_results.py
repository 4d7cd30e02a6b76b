"""A run folder — finished, interrupted, or written by the command line on
any machine — as arrays and dicts.

How the data is read (the docs' "zero copies" question): every array comes
from the folder's files through the extension's readers, which parse the
text with Rust's correctly rounded parser (a value is the file's value, bit
for bit). Snapshot arrays (``vtk/*.vtu``) are parsed straight into the
memory of a ``bytes`` object that the NumPy array is a view of: one pass
from the file, no copy after. Sample and damage columns pass once through a
Rust vector (they are small). Arrays are read-only views; ``.copy()`` one
to change it. Nothing is cached beyond the summary, so a folder that is
still being written reads as it is now.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path
from typing import Any, Dict, List, Optional, Union

import numpy as np

from . import _gkdem
from ._errors import OutputError

PathLike = Union[str, "os.PathLike[str]"]


def read_csv(path: PathLike) -> np.ndarray:
    """A numeric CSV of a run folder as a NumPy structured array (integer
    columns as int64, the rest as float64; an empty entry is NaN)."""
    cols = _gkdem.read_csv(os.fspath(path))
    if not cols:
        return np.zeros(0)
    arrays = [np.frombuffer(b, dtype=dt) for (_, dt, b) in cols]
    n = len(arrays[0])
    out = np.empty(n, dtype=[(name, dt) for (name, dt, _) in cols])
    for (name, _, _), a in zip(cols, arrays):
        out[name] = a
    return out


def _frame(a: np.ndarray) -> Any:
    try:
        import pandas as pd
    except ImportError:
        raise ImportError("a DataFrame needs pandas: pip install pandas (the NumPy array is .samples)") from None
    return pd.DataFrame({name: a[name] for name in a.dtype.names})


class Snapshot:
    """One snapshot of a specimen run (``vtk/particles_<step>.vtu`` and
    ``vtk/contacts_<step>.vtu``). Arrays are in SI units (m, N), in the
    files' order: particle ``k`` is row ``k``; contact ``c`` is row ``c``
    of the contact arrays and of :attr:`Run.damage`."""

    def __init__(self, folder: Path, step: int) -> None:
        self.step = step
        vtk = folder / "vtk"
        p = _gkdem.read_vtu(os.fspath(vtk / f"particles_{step:09d}.vtu"))
        c_path = vtk / f"contacts_{step:09d}.vtu"
        c = _gkdem.read_vtu(os.fspath(c_path)) if c_path.exists() else {}
        field = {k: float(_array(v)[0]) for k, v in p.get("field", {}).items()}
        #: Simulated time of the snapshot, s.
        self.time_s: float = field.get("time_s", float("nan"))
        #: Top-wall displacement over the height at the snapshot.
        self.strain: float = field.get("strain", float("nan"))
        #: Particle centres, m, shape (particles, 3).
        self.positions: np.ndarray = _array(p["points"]["Points"])
        pd_ = p.get("point_data", {})
        #: Particle displacements from the start, m, shape (particles, 3).
        self.displacement: Optional[np.ndarray] = _maybe(pd_, "displacement")
        #: Particle radii, m.
        self.radius: Optional[np.ndarray] = _maybe(pd_, "radius")
        #: 0 mastic, 1 aggregate.
        self.phase: Optional[np.ndarray] = _maybe(pd_, "phase")
        #: Mean D of each particle's contacts.
        self.particle_damage: Optional[np.ndarray] = _maybe(pd_, "damage")
        cells = c.get("cells", {})
        conn = _maybe(cells, "connectivity")
        #: Contact particle pairs (i, j), shape (contacts, 2).
        self.contacts: Optional[np.ndarray] = None if conn is None else conn.reshape(-1, 2)
        cd = c.get("cell_data", {})
        #: D of each contact.
        self.damage: Optional[np.ndarray] = _maybe(cd, "damage")
        #: 0 aggregate–aggregate, 1 aggregate–mastic, 2 mastic–mastic.
        self.contact_type: Optional[np.ndarray] = _maybe(cd, "type")
        #: Normal force of each contact, N (tension positive).
        self.normal_force: Optional[np.ndarray] = _maybe(cd, "normal_force")

    def __repr__(self) -> str:
        n = len(self.positions)
        m = 0 if self.contacts is None else len(self.contacts)
        return f"gkdem.Snapshot(step={self.step}, strain={self.strain:.6g}, particles={n}, contacts={m})"


def _array(entry: Any) -> np.ndarray:
    dtype, components, data = entry
    a = np.frombuffer(data, dtype=dtype)
    return a.reshape(-1, components) if components > 1 else a


def _maybe(section: Dict[str, Any], name: str) -> Optional[np.ndarray]:
    return _array(section[name]) if name in section else None


class Run:
    """A run folder. ``Run(path)`` opens any folder written by ``gkdem
    run`` (specimen, lab or two-particle), by :meth:`gkdem.Scene.run`, or
    by a sweep's variant."""

    def __init__(self, path: PathLike) -> None:
        self.path = Path(path)
        if not (self.path / "scene.resolved.toml").exists() and not (self.path / "summary.json").exists():
            raise OutputError(
                f"{self.path}: not a gkdem run folder (no scene.resolved.toml, no summary.json)",
                "2",
                os.fspath(self.path),
            )
        self._summary: Optional[Dict[str, Any]] = None

    @property
    def summary(self) -> Dict[str, Any]:
        """``summary.json`` as a dict (a run that has not finished has none:
        :class:`gkdem.OutputError`)."""
        if self._summary is None:
            p = self.path / "summary.json"
            if not p.exists():
                raise OutputError(
                    f"{p}: no summary yet (the run has not finished; resume it with gkdem.resume)",
                    "1",
                    os.fspath(p),
                )
            self._summary = json.loads(p.read_text())
        return self._summary

    @property
    def finished(self) -> bool:
        """Whether the run wrote its summary (it may still be resumable if
        it was interrupted after its last sample; see :attr:`checkpoint`)."""
        return (self.path / "summary.json").exists()

    @property
    def kind(self) -> str:
        """``"lab"``, ``"specimen"`` or ``"two_particle"``."""
        if (self.path / "load_displacement.csv").exists():
            return "lab"
        if (self.path / "vtk").is_dir() or (self.path / "damage.csv").exists():
            return "specimen"
        return "two_particle"

    @property
    def samples_file(self) -> Path:
        """The file of samples: ``load_displacement.csv`` (lab) or ``stress_strain.csv``."""
        lab = self.path / "load_displacement.csv"
        return lab if lab.exists() else self.path / "stress_strain.csv"

    @property
    def samples(self) -> np.ndarray:
        """The samples as a NumPy structured array, one field per CSV column
        (units in the names, and in the folder's ``outputs.md``)."""
        return read_csv(self.samples_file)

    def samples_frame(self) -> Any:
        """The samples as a pandas DataFrame."""
        return _frame(self.samples)

    @property
    def scene(self) -> "Any":
        """The scene as run (``scene.resolved.toml``)."""
        from ._scene import load

        return load(self.path / "scene.resolved.toml")

    @property
    def table10(self) -> Dict[str, Dict[str, Dict[str, float]]]:
        """Table 10's counts at the end: ``{"whole": …, "notch_zone": …}``,
        each ``{contact type: {contacts, damaged_over_075, broken, damage}}``."""
        s = self.summary
        if "table10_whole" not in s:
            raise OutputError(f"{self.path}: a {self.kind} run has no Table 10 counts", "2", os.fspath(self.path))
        return {"whole": s["table10_whole"], "notch_zone": s["table10_notch_zone"]}

    def table10_frame(self) -> Any:
        """Table 10 as a DataFrame indexed by (region, contact type)."""
        import pandas as pd

        rows = [
            dict(region=region, contact_type=t, **v)
            for region, types in self.table10.items()
            for t, v in types.items()
        ]
        return pd.DataFrame(rows).set_index(["region", "contact_type"])

    @property
    def damage(self) -> np.ndarray:
        """``damage.csv``: per contact its particles, type, notch zone, D at
        the peak sample and at the end (specimen runs)."""
        p = self.path / "damage.csv"
        if not p.exists():
            raise OutputError(
                f"{p}: none (written at the end of specimen runs by gkdem 0.1.0 of 2026-12-25 or later)",
                "1",
                os.fspath(p),
            )
        return read_csv(p)

    @property
    def damage_at_peak(self) -> np.ndarray:
        """D of each contact at the peak sample (the map of ``damage_map.png``)."""
        return self.damage["damage_at_peak"]

    @property
    def snapshot_steps(self) -> List[int]:
        """The steps of the snapshots in ``vtk/``, in order."""
        vtk = self.path / "vtk"
        if not vtk.is_dir():
            return []
        steps = [int(m.group(1)) for f in os.listdir(vtk) if (m := _SNAP.fullmatch(f))]
        return sorted(steps)

    def snapshot(self, step: Optional[int] = None, index: int = -1) -> Snapshot:
        """The snapshot at ``step``, or the ``index``-th one (default: the last)."""
        steps = self.snapshot_steps
        if not steps:
            raise OutputError(f"{self.path}: no snapshots (vtk/particles_*.vtu)", "1", os.fspath(self.path))
        if step is None:
            step = steps[index]
        elif step not in steps:
            raise OutputError(
                f"{self.path}: no snapshot at step {step} (there are {len(steps)}: {steps[0]} … {steps[-1]})",
                "2",
                os.fspath(self.path),
            )
        return Snapshot(self.path, step)

    @property
    def checkpoint(self) -> Optional[Path]:
        """The checkpoint ``gkdem.resume`` continues from, if there is one."""
        p = self.path / "checkpoint.bin"
        return p if p.exists() else None

    def __repr__(self) -> str:
        return f"gkdem.Run({os.fspath(self.path)!r})"


_SNAP = re.compile(r"particles_(\d+)\.vtu")
