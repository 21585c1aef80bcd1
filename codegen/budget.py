"""The time budget of one scene's derivation, shared by its stages.

Every stage (reading the scene, solving, simplifying, the numeric checks, CSE,
printing) runs inside ``budget.running(stage)``; the stage says what it is
working on with ``budget.at(key)`` (the scene key an expression came from,
e.g. ``path.given.theta``), so a stage that runs out of time is refused with
one line naming the stage and the key:

    scene.toml: path.given.theta: deriving the path: not decided within the
    budget of 30 s ...

How the time is enforced:

- In the main thread a SIGALRM timer (setitimer, repeating every 0.25 s until
  the stage ends, so a handler's exception swallowed by library code is raised
  again) interrupts SymPy wherever it is. The caller's SIGALRM handler and
  timer are put back when the outermost stage ends (an alarm of the caller's
  that fell due during a stage fires then).
- In any other thread signals cannot be used: a watcher thread raises the same
  exception in the deriving thread once the deadline has passed
  (PyThreadState_SetAsyncExc, delivered at its next bytecode, again every
  0.25 s), so SymPy is interrupted there too at no cost while it runs. Where
  that call does not exist (not CPython) the deadline is only checked between
  steps (``at``), so a single SymPy call may then overrun.

A stage may also take a shorter limit of its own (``seconds``): its expiry is a
StageTimeout the stage handles (e.g. a solver falling back to another method),
never the budget's SceneError.
"""

import ctypes
import signal
import threading
import time
from contextlib import contextmanager

from .errors import SceneError

DEFAULT_SECONDS = 30.0  # one scene, every stage, on the development machine (2 cores)
_REPEAT = 0.25  # seconds between repeated alarms once a deadline has passed
_WATCH_EVERY = 0.1  # seconds between a watcher's looks at the deadline (nested stages move it)

# CPython's PyThreadState_SetAsyncExc: an exception raised in another thread at its next bytecode
_ASYNC = getattr(getattr(ctypes, "pythonapi", None), "PyThreadState_SetAsyncExc", None)


class StageTimeout(Exception):
    """A stage's own limit (shorter than the budget) ran out: the stage decides what follows."""


class _Expired(BaseException):
    """Raised into the running code by the alarm or the watcher (BaseException: `except Exception` in a
    library does not swallow it)."""


class Budget:
    """`seconds` of wall time for one scene's derivation, from its creation (less `spent`)."""

    def __init__(self, seconds=DEFAULT_SECONDS, file="", spent=0.0):
        seconds = float(seconds)
        if not seconds > 0 or seconds != seconds or seconds == float("inf"):
            raise ValueError(f"a budget is a positive finite number of seconds, got {seconds!r}")
        self.seconds, self.file = seconds, str(file)
        self.deadline = time.monotonic() + seconds - spent
        self.stage, self.key = "", ""
        self._stack = []  # deadlines of the running stages, innermost last
        self._old = None  # the SIGALRM handler before the outermost stage
        self._watcher = None  # in another thread: (its id, the stop event, the watcher thread)

    def left(self):
        return self.deadline - time.monotonic()

    def spent(self):
        return self.seconds - self.left()

    def at(self, key, stage=None):
        """Say which scene key (and stage) is being worked on; refuse if the budget is spent."""
        self.key = key
        if stage is not None:
            self.stage = stage
        if time.monotonic() >= self.deadline:
            raise self.error()

    def error(self):
        where = f"{self.stage}: " if self.stage else ""
        return SceneError(
            self.file,
            self.key,
            f"{where}not decided within the budget of {self.seconds:g} s "
            "(an expression too costly to derive: simplify it, or allow more with --budget SECONDS)",
        )

    @contextmanager
    def running(self, stage, key=None, seconds=None):
        """Run a stage under the budget (and under its own `seconds`, if given: StageTimeout)."""
        saved = (self.stage, self.key)
        self.stage = stage
        if key is not None:
            self.key = key
        if time.monotonic() >= self.deadline:
            raise self.error()
        own = time.monotonic() + seconds if seconds is not None else float("inf")
        limit = min(own, self.deadline, *self._stack[-1:])
        expired = False
        self._push(limit)
        try:
            yield self
        except _Expired:
            expired = True
        finally:
            self._pop()
        if expired and (time.monotonic() >= self.deadline or own >= self.deadline):
            raise self.error()
        self.stage, self.key = saved
        if expired:
            raise StageTimeout(f"{stage}: more than {seconds:g} s")

    # -- the mechanisms ------------------------------------------------------------------
    def _push(self, limit):
        self._stack.append(limit)
        if threading.current_thread() is threading.main_thread():
            if len(self._stack) == 1:  # the caller's handler and timer, given back by _pop
                self._old = signal.signal(signal.SIGALRM, self._on_alarm)
                self._old_timer = (signal.getitimer(signal.ITIMER_REAL), time.monotonic())
            self._arm()
        elif len(self._stack) == 1 and _ASYNC is not None:
            stop = threading.Event()
            tid = threading.get_ident()
            watcher = threading.Thread(target=self._watch, args=(tid, stop), daemon=True, name="contactgen-budget")
            self._watcher = (tid, stop, watcher)
            watcher.start()

    def _pop(self):
        self._stack.pop()
        if threading.current_thread() is threading.main_thread():
            if self._stack:
                self._arm()
            else:
                signal.setitimer(signal.ITIMER_REAL, 0)
                signal.signal(signal.SIGALRM, self._old if self._old is not None else signal.SIG_DFL)
                (delay, interval), t0 = self._old_timer
                if delay > 0:  # due during the stage: at once now
                    signal.setitimer(signal.ITIMER_REAL, max(1e-3, delay - (time.monotonic() - t0)), interval)
        elif not self._stack and self._watcher is not None:
            tid, stop, watcher = self._watcher
            self._watcher = None
            while True:  # stop the watcher, then drop an exception it raised that is not delivered yet
                try:
                    stop.set()
                    watcher.join()
                    _ASYNC(ctypes.c_ulong(tid), None)
                    return
                except _Expired:
                    continue

    def _arm(self):
        signal.setitimer(signal.ITIMER_REAL, max(1e-3, self._stack[-1] - time.monotonic()), _REPEAT)

    def _on_alarm(self, signum, frame):
        if self._stack and time.monotonic() >= self._stack[-1]:
            raise _Expired()

    def _watch(self, tid, stop):
        """In a thread of its own: raise _Expired in thread `tid` once the innermost deadline passed."""
        while not stop.is_set():
            try:
                left = self._stack[-1] - time.monotonic()
            except IndexError:
                return
            if left > 0:
                stop.wait(min(left, _WATCH_EVERY))
                continue
            _ASYNC(ctypes.c_ulong(tid), ctypes.py_object(_Expired))
            stop.wait(_REPEAT)


def ensure(budget, file=""):
    """The budget a function was given, or a fresh default one."""
    if budget is None:
        return Budget(DEFAULT_SECONDS, file)
    if isinstance(budget, Budget):
        return budget
    return Budget(budget, file)
