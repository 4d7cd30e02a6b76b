"""Progress of a run in Python: a tqdm bar by default (the notebook widget
in Jupyter, a text bar on a terminal), nothing when asked, or the user's
callable, which gets a dict per report (``step``, ``total_steps``,
``steps_per_s``, ``seconds_left``, ``strain``, ``stress_gross_pa``,
``displacement_m``, ``load_n``, ``damage``, ``label``, ``finished``) at
most every 0.1 s and once at the end, on the calling thread."""

from __future__ import annotations

import sys
from typing import Any, Callable, Dict, Optional, Union

Progress = Union[None, bool, Callable[[Dict[str, Any]], Any]]


def _in_notebook() -> bool:
    shell = sys.modules.get("IPython")
    if shell is None:
        return False
    try:
        ip = shell.get_ipython()  # type: ignore[attr-defined]
    except Exception:
        return False
    return ip is not None and "IPKernelApp" in getattr(ip, "config", {})


class _Bar:
    """A tqdm bar opened at the first report and closed at the last."""

    def __init__(self, tqdm: Any) -> None:
        self._tqdm = tqdm
        self._bar: Optional[Any] = None

    def __call__(self, r: Dict[str, Any]) -> None:
        if self._bar is None:
            self._bar = self._tqdm(total=r["total_steps"], desc=r["label"], unit="step", dynamic_ncols=True)
        bar = self._bar
        bar.n = r["step"]
        if r.get("strain") is not None:
            bar.set_postfix_str(
                f"strain {r['strain']:.5f}, {r['stress_gross_pa'] / 1e6:.3f} MPa, D {r['damage']:.3f}",
                refresh=False,
            )
        elif r.get("load_n") is not None:
            bar.set_postfix_str(
                f"{r['displacement_m'] * 1e3:.4f} mm, {r['load_n'] / 1e3:.4f} kN",
                refresh=False,
            )
        bar.refresh()
        if r["finished"]:
            bar.close()


def callback(progress: Progress) -> Optional[Callable[[Dict[str, Any]], Any]]:
    """The callable the extension calls, for the ``progress`` argument.

    ``None`` (the default): a tqdm bar in a notebook or on a terminal when
    tqdm is installed, else nothing. ``True``: a tqdm bar (ImportError
    without tqdm). ``False``: nothing. A callable: itself.
    """
    if progress is False:
        return None
    if callable(progress):
        return progress
    if progress is True or _in_notebook() or sys.stderr.isatty():
        try:
            from tqdm.auto import tqdm
        except ImportError:
            if progress is True:
                raise ImportError("progress=True needs tqdm: pip install tqdm") from None
            return None
        return _Bar(tqdm)
    return None
