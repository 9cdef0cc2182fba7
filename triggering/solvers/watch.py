"""Watching a running kernel from a second thread: its progress, and a
prompt stop on Ctrl-C.

The compiled kernels release the GIL (``nogil``) and write, at every
accepted step, the time reached and the number of slip onsets so far into
their ``carry`` array (``K_T``, ``K_N_ON``); a kernel stops at its next
step, with status ``INTERRUPTED``, once ``stats[S_STOP]`` is set.  Neither
changes what is computed: a watched run is bit-identical to an unwatched
one.  Python runs its own SIGINT handler only between bytecodes, so while
the main thread is inside a kernel a Ctrl-C would wait for the kernel to
return; :class:`Watch` sees it at once through ``signal.set_wakeup_fd``
(the C-level handler writes the signal number there) and sets the stop.
"""
from __future__ import annotations

import os
import select
import signal
import threading

from .base import K_N_ON, K_T, S_STOP


class Watch:
    """While the ``with`` block runs, call ``progress(t, n_onsets)`` every
    ``period`` s from a second thread with the kernel's time reached and
    onsets so far, and stop ``integration`` at its next step on Ctrl-C (in
    the main thread only: the signal wake-up needs it)."""

    def __init__(self, integration, progress=None, period: float = 0.2):
        self.integ, self.progress, self.period = integration, progress, period
        self._done = threading.Event()
        self._pipe = None
        self._old_fd = None

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            r, w = os.pipe()
            os.set_blocking(w, False)
            try:
                self._old_fd = signal.set_wakeup_fd(w, warn_on_full_buffer=False)
                self._pipe = (r, w)
            except ValueError:        # not where signals can be watched: progress only
                os.close(r)
                os.close(w)
        self._thread = threading.Thread(target=self._run, name="triggering-watch", daemon=True)
        self._thread.start()
        return self

    def _run(self) -> None:
        r = self._pipe[0] if self._pipe else None
        while not self._done.is_set():
            if r is not None:
                ready, _, _ = select.select([r], [], [], self.period)
                if ready and signal.SIGINT in os.read(r, 64):
                    self.integ.stats[S_STOP] = 1
            else:
                self._done.wait(self.period)
            if self.progress is not None and not self._done.is_set():
                t = float(self.integ.carry[K_T])
                if t == t:
                    self.progress(t, int(self.integ.carry[K_N_ON]))

    def __exit__(self, *exc):
        self._done.set()
        if self._pipe is not None:
            try:                      # wake the thread from its select at once
                os.write(self._pipe[1], b"\0")
            except OSError:           # the pipe is full: it is awake anyway
                pass
        self._thread.join()
        if self._pipe is not None:
            signal.set_wakeup_fd(self._old_fd)
            for fd in self._pipe:
                os.close(fd)
        return False
