"""Shared by the snapshot scripts (notch_zone_readings.py,
mid_plane_forces.py, plane_crossing_contacts.py): gkdem's ASCII VTU
snapshots and the scene's lengths."""
import re
import sys
import tomllib
from pathlib import Path

import numpy as np


def arrays(path):
    """The ASCII DataArrays of a VTU file, by name."""
    text = Path(path).read_text()
    out = {}
    for m in re.finditer(r'<DataArray type="(\w+)" Name="(\w+)"[^>]*>(.*?)</DataArray>', text, re.S):
        kind, name, body = m.groups()
        dtype = np.float64 if kind.startswith("Float") else np.int64
        out[name] = np.array(body.split(), dtype=dtype)
    return out


def mm(value):
    """'8 mm' -> metres."""
    number, unit = value.split()
    return float(number) * {"mm": 1e-3, "m": 1.0, "cm": 1e-2}[unit]


def run_and_snapshot(argv, usage):
    """`RUN_FOLDER [SNAPSHOT_STEP]` from the command line: the run folder,
    its resolved scene's [specimen] table, the contact snapshot (the last
    one unless a step is given) and its step; the usage text when no folder
    is given."""
    if len(argv) < 2:
        sys.exit(usage)
    run = Path(argv[1])
    specimen = tomllib.loads((run / "scene.resolved.toml").read_text())["specimen"]
    snaps = sorted((run / "vtk").glob("contacts_*.vtu"))
    if len(argv) > 2:
        snaps = [run / "vtk" / f"contacts_{int(argv[2]):09d}.vtu"]
    if not snaps or not snaps[-1].is_file():
        sys.exit(f"{run}: no contact snapshot (vtk/contacts_*.vtu) there")
    snap = snaps[-1]
    return run, specimen, snap, int(snap.stem.split("_")[1])
