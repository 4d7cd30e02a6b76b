"""Scenes: load a file (or the embedded default, or TOML text), apply
overrides, validate (the same errors as ``gkdem check``), estimate, check
and run."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any, Dict, List, Optional, Union

from . import _gkdem
from ._errors import SceneError
from ._overrides import Overrides, as_list
from ._progress import Progress, callback

if TYPE_CHECKING:
    from ._results import Run

PathLike = Union[str, "os.PathLike[str]"]


def command_line(verb: str, *args: Any) -> List[str]:
    """What a summary records for a call from Python: the interpreter and
    the command line call that does the same."""
    head = f"{sys.executable} (gkdem Python package {_gkdem.__version__})"
    return [head, verb] + [str(a) for a in args if a is not None]


class Scene:
    """A validated scene. Construct with :func:`load`, :func:`default_scene`
    or :func:`from_toml`; a bad file or override raises
    :class:`gkdem.SceneError` naming the key and the value."""

    def __init__(self, native: Any, text: Optional[str] = None) -> None:
        self._native = native
        self._text = text  # set for scenes made from TOML text

    @property
    def name(self) -> str:
        """``scene.name``."""
        return self._native.name

    @property
    def kind(self) -> str:
        """``"two_particle"``, ``"specimen"`` or ``"lab"``."""
        return self._native.kind

    @property
    def toml(self) -> str:
        """The scene as TOML after the overrides (what checkpoints store)."""
        return self._native.toml

    @property
    def source(self) -> str:
        """The file it was read from."""
        return self._native.source

    @property
    def overrides(self) -> List[str]:
        """The overrides applied, as ``--set`` strings."""
        return list(self._native.overrides)

    def with_overrides(self, overrides: Overrides) -> "Scene":
        """The same scene file with more overrides (applied after these)."""
        more = self.overrides + as_list(overrides)
        if self._text is not None:
            return from_toml(self._text, more, self.source)
        if self.source.endswith("(embedded)"):
            return default_scene(more)
        return load(self.source, more)

    def estimate(self, max_memory_gib: Optional[float] = None) -> Dict[str, float]:
        """The estimate a run is judged on before it starts, without
        generating the specimen: ``particles`` (an upper estimate for
        random packings), ``contacts``, ``steps``, ``samples``,
        ``snapshots``, ``memory_bytes``, ``snapshot_bytes``, ``aggregates``,
        ``specimen_seconds``. Raises :class:`gkdem.RunError` where ``gkdem
        run`` would refuse the estimate."""
        return self._native.estimate(max_memory_gib)

    def check(
        self, backend: str = "auto", precision: str = "auto", max_memory_gib: Optional[float] = None
    ) -> Dict[str, Any]:
        """``gkdem check``: the estimate, the specimen built (cached), the
        Δt bound, the GPU adapter, and the expected wall time from half a
        second of stepping."""
        return self._native.check(backend, precision, max_memory_gib)

    def run(
        self,
        out: Optional[PathLike] = None,
        backend: str = "auto",
        precision: str = "auto",
        checkpoint_every: Optional[int] = None,
        max_memory_gib: Optional[float] = None,
        progress: Progress = None,
    ) -> "Run":
        """Run the scene in this process, as ``gkdem run`` does (the same
        folder, files and summary); returns the run folder as a
        :class:`gkdem.Run`. Ctrl-C stops it with a checkpoint and raises
        :class:`gkdem.RunInterrupted` (``gkdem.resume(folder)`` goes on).

        ``out`` defaults to ``out/<scene name>/``; ``backend`` is ``auto``
        (the GPU when there is one), ``cpu`` or ``gpu``; ``progress`` is a
        tqdm bar by default (see :mod:`gkdem._progress`)."""
        from ._results import Run

        out_s = None if out is None else os.fspath(out)
        sets = [x for o in self.overrides for x in ("--set", o)]
        line = command_line(
            "run", self.source, *(["--out", out_s] if out_s else []), "--backend", backend,
            "--precision", precision, *sets,
        )
        folder = _gkdem.run_scene(
            self._native,
            out_s,
            backend,
            precision,
            checkpoint_every,
            max_memory_gib,
            callback(progress),
            line,
        )
        return Run(folder)

    def __repr__(self) -> str:
        return f"gkdem.Scene(name={self.name!r}, kind={self.kind!r}, source={self.source!r}, overrides={self.overrides!r})"


def _made(make: Any, sets: List[str]) -> Any:
    """``make()``, a SceneError's ``value`` taken from the override that set its key."""
    try:
        return make()
    except SceneError as e:
        e._from_overrides(sets)
        raise


def load(path: PathLike, overrides: Overrides = None) -> Scene:
    """Read, override and validate a scene file. ``overrides`` is a dict
    (``{"contacts.mastic_mastic.tensile_strength": "5 MPa"}``), a list of
    ``"key.path=VALUE"`` strings (the ``--set`` grammar) or one such string."""
    sets = as_list(overrides)
    return Scene(_made(lambda: _gkdem.load_scene(os.fspath(path), sets), sets))


def default_scene(overrides: Overrides = None) -> Scene:
    """The embedded default scene (``gkdem run`` with no file): a small
    notched GK-Bilinear mastic specimen that cracks in under a minute."""
    sets = as_list(overrides)
    return Scene(_made(lambda: _gkdem.default_scene(sets), sets))


def from_toml(text: str, overrides: Overrides = None, path: PathLike = "<toml>") -> Scene:
    """A scene from TOML text. ``path`` names it in errors; relative paths
    in it (material files) are read from the current folder."""
    sets = as_list(overrides)
    return Scene(_made(lambda: _gkdem.scene_from_toml(text, os.fspath(path), sets), sets), text)


def as_scene(scene: Union[Scene, PathLike], overrides: Overrides = None) -> Scene:
    """A :class:`Scene` from a scene or a path, with ``overrides`` applied."""
    if isinstance(scene, Scene):
        return scene.with_overrides(overrides) if overrides else scene
    return load(scene, overrides)
