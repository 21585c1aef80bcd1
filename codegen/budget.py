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
  again) interrupts SymPy wherever it is.
- In any other thread signals cannot be used: a trace function (sys.settrace,
  this thread only) checks the deadline every 1024 Python calls, so SymPy is
  interrupted there too. Where a tracer is already installed (a debugger,
  coverage) it is left alone and the deadline is only checked between steps
  (``at``), so a single SymPy call may then overrun.

A stage may also take a shorter limit of its own (``seconds``): its expiry is a
StageTimeout the stage handles (e.g. a solver falling back to another method),
never the budget's SceneError.
"""

import signal
import sys
import threading
import time
from contextlib import contextmanager

from .errors import SceneError

DEFAULT_SECONDS = 30.0   # one scene, every stage, on the development machine (2 cores)
_REPEAT = 0.25           # seconds between repeated alarms once a deadline has passed
_TRACE_EVERY = 1024      # Python calls between two deadline checks in a thread


class StageTimeout(Exception):
    """A stage's own limit (shorter than the budget) ran out: the stage decides what follows."""


class _Expired(BaseException):
    """Raised into the running code by the alarm or the tracer (BaseException: `except Exception` in a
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
        self._stack = []   # deadlines of the running stages, innermost last
        self._old = None   # the SIGALRM handler before the outermost stage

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
        return SceneError(self.file, self.key, f"{where}not decided within the budget of {self.seconds:g} s "
                          "(an expression too costly to derive: simplify it, or allow more with --budget SECONDS)")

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
            if len(self._stack) == 1:
                self._old = signal.signal(signal.SIGALRM, self._on_alarm)
            self._arm()
        elif len(self._stack) == 1 and sys.gettrace() is None:
            sys.settrace(self._tracer())
            self._traced = True

    def _pop(self):
        self._stack.pop()
        if threading.current_thread() is threading.main_thread():
            if self._stack:
                self._arm()
            else:
                signal.setitimer(signal.ITIMER_REAL, 0)
                signal.signal(signal.SIGALRM, self._old if self._old is not None else signal.SIG_DFL)
        elif not self._stack and getattr(self, "_traced", False):
            sys.settrace(None)
            self._traced = False

    def _arm(self):
        signal.setitimer(signal.ITIMER_REAL, max(1e-3, self._stack[-1] - time.monotonic()), _REPEAT)

    def _on_alarm(self, signum, frame):
        if self._stack and time.monotonic() >= self._stack[-1]:
            raise _Expired()

    def _tracer(self):
        count = 0

        def trace(frame, event, arg):
            nonlocal count
            count += 1
            if count % _TRACE_EVERY == 0 and self._stack and time.monotonic() >= self._stack[-1]:
                raise _Expired()
            return None
        return trace


def ensure(budget, file=""):
    """The budget a function was given, or a fresh default one."""
    if budget is None:
        return Budget(DEFAULT_SECONDS, file)
    if isinstance(budget, Budget):
        return budget
    return Budget(budget, file)
