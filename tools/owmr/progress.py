"""The one progress display of owmr's commands, on tqdm.

On a terminal it is tqdm's bar on stderr, redrawn at most twice a second. When
stderr is a file or a pipe (a CI log, ``owmr vcan``'s guest console) it
prints one plain line per update instead, without carriage returns, and only
every few seconds or when another tenth of the total is done.
"""

import sys
import time

from tqdm import tqdm

TTY_INTERVAL_S = 0.5
LOG_INTERVAL_S = 5.0


class _Lines:
    """A file for tqdm that turns each redraw (``\\r`` + text) into one plain line."""

    def __init__(self, out):
        self.out = out

    def write(self, text):
        for part in text.replace("\r", "\n").split("\n"):
            part = part.strip()
            if part:
                self.out.write(part + "\n")

    def flush(self):
        self.out.flush()


class Progress:
    """A progress line: ``update(n, text)`` with the amount done of ``total`` and a short status.

    Without a total (``owmr send goto`` has no end but the target) the line is
    the status text alone. ``quiet`` shows nothing. Use as a context manager,
    or call close().
    """

    def __init__(self, total=None, unit="step", quiet=False, stream=None):
        self.stream = stream = stream or sys.stderr
        self.total = total
        self.tty = stream.isatty()
        self.interval = TTY_INTERVAL_S if self.tty else LOG_INTERVAL_S
        self.last_t = time.monotonic()
        self.last_tenth = 0
        self.bar = None
        if not quiet:
            # miniters=1 and refreshes made here only: tqdm redraws at this
            # class's pace, not on its own monitor thread's.
            self.bar = tqdm(total=total, unit=unit, file=stream if self.tty else _Lines(stream),
                            ncols=None if self.tty else 0, dynamic_ncols=self.tty, miniters=1,
                            mininterval=float("inf"), leave=True,
                            bar_format=None if total else "{desc}")

    def update(self, n=0, text=None):
        """Sets the amount done to n and the status to text; redraws if it is time."""
        if self.bar is None:
            return
        tenth = 0
        if self.total:
            self.bar.n = n = min(n, self.total)
            tenth = int(10 * n / self.total)
        if text is not None:
            if self.total:
                self.bar.set_postfix_str(text, refresh=False)
            else:
                self.bar.set_description_str(text, refresh=False)
        now = time.monotonic()
        if now - self.last_t >= self.interval or (not self.tty and tenth > self.last_tenth):
            self.last_t, self.last_tenth = now, tenth
            self.bar.refresh()

    def write(self, line):
        """Prints a line of its own (a result) without breaking the bar."""
        if self.bar is None:
            print(line, file=self.stream)
        else:
            self.bar.write(line, file=self.stream)

    def close(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
