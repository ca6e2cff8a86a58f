"""A small progress reporter for long work (decomposition, demonstration collection, sweeps).

On a TTY it redraws one status line on stderr with count, elapsed time, rate and ETA. Otherwise
(CI logs, pipes) it prints a plain line at most every ``min_interval_s`` seconds and always for the
last item, so logs stay short and contain no carriage returns.

We keep our own ~60 lines instead of depending on tqdm: we need only count/elapsed/ETA and the
sparse non-TTY mode, and the same output from library code, the CLI and subprocess workers.

Example
-------
>>> with Progress(3, "decompose", enabled=False) as p:
...     for name in ["a", "b", "c"]:
...         p.note(name)        # shown while the item runs
...         p.update(1, name)   # advance after it is done
"""

from __future__ import annotations

import sys
import time
from typing import TextIO


def format_duration(seconds: float) -> str:
    """``"42.0 s"`` below a minute, else ``"m:ss"`` or ``"h:mm:ss"``."""
    if seconds < 60:
        return f"{seconds:.1f} s"
    m, s = divmod(int(round(seconds)), 60)
    h, m = divmod(m, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class Progress:
    """Progress over ``total`` items, written to ``stream`` (default ``sys.stderr``).

    Parameters
    ----------
    total : int
        Number of items.
    desc : str
        Label at the start of every line.
    stream : text stream or None
        Destination; ``None`` means the current ``sys.stderr``.
    enabled : bool
        ``False`` makes every method a no-op (quiet mode).
    min_interval_s : float, s
        Non-TTY only: minimum time between two printed lines (the last item is always printed).
    """

    def __init__(self, total: int, desc: str = "", *, stream: TextIO | None = None,
                 enabled: bool = True, min_interval_s: float = 10.0):
        self.total, self.desc, self.enabled = int(total), desc, enabled
        self.stream = stream if stream is not None else sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.min_interval_s = min_interval_s
        self.n = 0
        self.fraction: float | None = None  # of the work, when items differ in cost
        self.t0 = time.monotonic()
        self._last_print = -float("inf")

    def elapsed_s(self) -> float:
        return time.monotonic() - self.t0

    def _line(self, text: str) -> str:
        el = self.elapsed_s()
        s = f"{self.desc}: {self.n}/{self.total}  {format_duration(el)}"
        if 0 < self.n < self.total:
            rate = self.n / el if el > 0 else float("inf")
            f = self.fraction
            left = (self.total - self.n) / rate if f is None else el * (1.0 - f) / f if f > 0 else float("inf")
            s += f"  {rate:.2g} it/s  ETA {format_duration(left)}"
        return f"{s}  {text}".rstrip()

    def _emit(self, text: str, force: bool = False) -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if self.tty:
            self.stream.write("\r\x1b[2K" + self._line(text))
        elif force or now - self._last_print >= self.min_interval_s:
            self.stream.write(self._line(text) + "\n")
        else:
            return
        self._last_print = now
        self.stream.flush()

    def note(self, text: str) -> None:
        """Show what is running now without advancing (TTY only; logs get it with ``update``)."""
        if self.tty:
            self._emit(text)

    def update(self, n: int = 1, text: str = "", fraction: float | None = None) -> None:
        """Advance by ``n`` items; ``text`` describes the item just finished.

        ``fraction``, when the items differ in cost: the part of the whole work done now (0–1),
        from which the ETA is told instead of from the count of items.
        """
        if fraction is not None:
            self.fraction = float(fraction)
        self.n += n
        self._emit(text, force=self.n >= self.total)

    def close(self, text: str = "") -> None:
        """Finish the TTY line (and print ``text`` as a final line if given)."""
        if self.enabled and self.tty:
            self.stream.write("\n")
        if self.enabled and text:
            self.stream.write(f"{self.desc}: {text}\n")
        if self.enabled:
            self.stream.flush()

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
