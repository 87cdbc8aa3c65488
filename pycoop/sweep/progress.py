"""The progress line of a sweep on stderr: points done, rate and time left."""
import math
import sys
import time

__all__ = ["Progress"]


class Progress:
    """A progress line on ``stream`` (stderr): redrawn every 0.2 s on a terminal, else every 10 % or 10 s.

    Parameters
    ----------
    total : int
        Points of the sweep.
    done : int
        Points already finished (resumed).
    enabled : bool
        False: count silently.
    stream : file, optional
        Default ``sys.stderr``.
    """

    def __init__(self, total, done, enabled, stream=None):
        self.total, self.done0, self.done = total, done, done
        self.enabled = enabled
        self.stream = stream or sys.stderr
        self.tty = getattr(self.stream, "isatty", lambda: False)()
        self.start = time.perf_counter()
        self.last = -1.0
        self.last_pct = -1
        self.last_done = None

    def update(self, n=1, final=False):
        """Count ``n`` more finished points; ``final=True`` draws the last line."""
        self.done += n
        if not self.enabled:
            return
        now = time.perf_counter()
        pct = int(100 * self.done / max(self.total, 1))
        if final and self.last_done == self.done:
            return
        if not final and (now - self.last < (0.2 if self.tty else 10.0)) and (self.tty or pct < self.last_pct + 10):
            return
        self.last, self.last_pct, self.last_done = now, pct, self.done
        elapsed = now - self.start
        new = self.done - self.done0
        rate = new / elapsed if elapsed > 0 else 0.0
        left = (self.total - self.done) / rate if rate > 0 else float("nan")
        width = 24
        fill = int(width * self.done / max(self.total, 1))
        bar = "#" * fill + "-" * (width - fill)
        eta = "--:--" if not math.isfinite(left) else f"{int(left // 60):d}:{int(left % 60):02d}"
        text = (f"sweep [{bar}] {self.done}/{self.total} points ({pct:3d} %), {rate:.1f} points/s, "
                f"{elapsed:.1f} s elapsed, about {eta} left")
        if self.tty:
            print("\r" + text, end="\n" if final else "", file=self.stream, flush=True)
        else:
            print(text, file=self.stream, flush=True)
