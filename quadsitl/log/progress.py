"""Progress bars for long runs (``quadsitl fly``, campaigns): tqdm on stderr, on a terminal
only, so JSON on stdout stays clean and a pipe or a log file gets nothing."""

from __future__ import annotations

import shutil
import sys
from typing import Any, TextIO

from tqdm import tqdm


def progress_bar(total: float, *, unit: str, stream: TextIO | None = None,
                 enabled: bool | None = None, **kw: Any) -> tqdm:
    """A tqdm bar over ``total`` units; ``enabled`` None: when ``stream`` is a terminal."""
    stream = stream if stream is not None else sys.stderr
    if enabled is None:
        isatty = getattr(stream, "isatty", None)
        enabled = bool(isatty and isatty())
    # a pseudo-terminal may report a 0 × 0 screen, on which tqdm draws nothing
    size = shutil.get_terminal_size()
    return tqdm(total=total, unit=unit, file=stream, disable=not enabled,
                ncols=size.columns or 100, nrows=size.lines or 24, **kw)
