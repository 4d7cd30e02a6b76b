"""The exceptions gkdem raises: one per kind of failure of the library, with
the fields that say what to fix. The command line's exit codes are kept on
each (``exit_code``): 2 for bad input, 130 for an interrupted run, 1 else."""

from __future__ import annotations

import re
from typing import Optional

__all__ = [
    "GkdemError",
    "SceneError",
    "UsageError",
    "RunError",
    "GkdemIOError",
    "OutputError",
    "RunInterrupted",
]


class GkdemError(Exception):
    """Any error of gkdem. ``str(e)`` is the command line's message."""

    def __init__(self, message: str, exit_code: str = "1", *fields: str) -> None:
        super().__init__(message)
        self.message_text = message
        self.exit_code = int(exit_code)


class SceneError(GkdemError, ValueError):
    """A scene, sweep or calibration file (or an override) is invalid.

    Attributes: ``file`` (the file, or the embedded scene's name), ``key``
    (the dotted key path, e.g. ``contacts.mastic_mastic.tensile_strength``),
    ``reason`` (what is wrong) and ``value`` (the bad value as the message
    quotes it, or ``None`` where the message quotes none).
    """

    def __init__(self, message: str, exit_code: str, file: str, key: str, reason: str) -> None:
        super().__init__(message, exit_code)
        self.file = file
        self.key = key
        self.reason = reason
        quoted = re.findall(r"`([^`]*)`", reason)
        got = re.search(r"\bgot (\S+)", reason)
        self.value: Optional[str] = quoted[0] if quoted else (got.group(1).rstrip(",;.") if got else None)

    def _from_overrides(self, overrides: "list[str]") -> None:
        """Where the bad key was set by an override, its value as given."""
        for o in reversed(overrides):
            k, sep, v = o.partition("=")
            if sep and k.strip() == self.key:
                self.value = v.strip()
                return


class UsageError(GkdemError, ValueError):
    """An argument is invalid (a backend name, a negative memory, ...)."""


class RunError(GkdemError, RuntimeError):
    """A run failed: a numerical blow-up caught by the watchdog, a setting
    the backend cannot run, a refused estimate."""


class GkdemIOError(GkdemError, OSError):
    """A file could not be read or written; ``path`` names it."""

    def __init__(self, message: str, exit_code: str, path: str) -> None:
        GkdemError.__init__(self, message, exit_code)
        self.path = path

    def __str__(self) -> str:
        return self.message_text


class OutputError(GkdemError, OSError):
    """An output (or a run folder's file being read) is bad; ``path`` names it."""

    def __init__(self, message: str, exit_code: str, path: str) -> None:
        GkdemError.__init__(self, message, exit_code)
        self.path = path

    def __str__(self) -> str:
        return self.message_text


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C (or another signal) stopped a run: it wrote its checkpoint and
    every output first, as ``gkdem run`` does. ``gkdem.resume(folder)``
    continues it. A ``KeyboardInterrupt``, so code that stops on Ctrl-C
    still stops."""

    def __init__(self, message: str, exit_code: str = "130", *fields: str) -> None:
        super().__init__(message)
        self.exit_code = int(exit_code)
