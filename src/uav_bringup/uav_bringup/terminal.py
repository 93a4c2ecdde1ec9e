"""``uav-mission``'s terminal: node log lines prefixed with the node's name, one progress line."""

import os
import sys
import threading
import time

PROGRESS_TTY_S = 0.2     # [s] progress refresh on a terminal
PROGRESS_PLAIN_S = 5.0   # [s] progress line period otherwise


class Terminal:
    """
    Node log lines prefixed with the node's name, and one progress line.

    A closed output (``uav-mission | head -3``) is not an error: the terminal goes quiet and
    the mission runs to its end, stops its nodes and writes its result as usual.

    """

    def __init__(self, quiet=False, progress=True, stream=None):
        self.stream = stream or sys.stdout
        self.tty = self.stream.isatty()
        self.quiet = quiet
        self.progress_on = progress
        self.closed = False
        self._lock = threading.Lock()
        self._progress_shown = False
        self._last_plain = 0.0

    def _write(self, text, flush=True):
        if self.closed:
            return
        try:
            self.stream.write(text)
            if flush:
                self.stream.flush()
        except (BrokenPipeError, ValueError, OSError):
            self._close()

    def _close(self):
        """Write nowhere from now on: the reader went away (and the exit flush must succeed)."""
        self.closed = True
        devnull = open(os.devnull, 'w')  # noqa: SIM115 - lives until the process exits
        if self.stream is sys.stdout:
            try:
                os.dup2(devnull.fileno(), sys.stdout.fileno())
            except (OSError, ValueError):
                pass
            sys.stdout = devnull
        self.stream = devnull

    def _clear(self):
        if self._progress_shown:
            self._write('\r\033[K', flush=False)
            self._progress_shown = False

    def say(self, text):
        with self._lock:
            self._clear()
            self._write(text + '\n')

    def echo(self, name, line):
        if not self.quiet:
            self.say(f'[{name}] {line}')

    def progress(self, text, force=False):
        if not self.progress_on:
            return
        with self._lock:
            if self.tty:
                self._write('\r\033[K' + text)
                self._progress_shown = True
            elif force or time.monotonic() - self._last_plain >= PROGRESS_PLAIN_S:
                self._last_plain = time.monotonic()
                self._write(text + '\n')

    def done(self):
        with self._lock:
            if self._progress_shown:
                self._progress_shown = False
                self._write('\n')
