"""Run a function in a process of its own, with a time limit.

Every analyzer run (and every certificate check) goes through
:func:`start`: the harness forks, the child runs the function and writes its
JSON-able answer to a pipe, the parent waits with a deadline.  So an
exception, ``os._exit``, a segfault, a hang or an answer that is not JSON
ends one child, never the campaign, and the parent learns which it was.

The child is forked, not spawned: it inherits the problem already built and
the analyzer class already imported (no per-run start-up of seconds), and
this works the same inside a Dask worker, whose processes are daemonic and
may not use :mod:`multiprocessing`.  Hence POSIX only.
"""

from __future__ import annotations

import ctypes
import faulthandler
import json
import os
import select
import signal
import sys
import tempfile
import threading
import time
import traceback
import weakref
from dataclasses import dataclass

#: Characters of a child's stderr kept in a row's message.
TAIL_CHARS = 2000
#: Seconds the answer's pipe is read after the child has exited (see :meth:`Child._drain`).
DRAIN_S = 1.0


@dataclass
class Outcome:
    """How a child ended.

    ``kind`` is ``"ok"`` (``value`` holds the answer), ``"error"`` (the
    function raised, or the answer was not JSON), ``"crash"`` (the process
    died without answering: ``os._exit``, a signal) or ``"timeout"``.
    """

    kind: str
    value: object = None
    message: str = ""
    wall_s: float = float("nan")
    cpu_s: float = float("nan")


#: The children started and not yet finished (see :meth:`Child.wait`).
_LIVE: "weakref.WeakSet[Child]" = weakref.WeakSet()


class Child:
    """A forked child running ``fn(*args)``; poll it until :attr:`outcome` is set."""

    def __init__(self, fn, args, kill_after_s: float):
        self.kill_after_s = kill_after_s
        self._log = tempfile.TemporaryFile()
        read_fd, write_fd = os.pipe()
        # CLOCK_MONOTONIC is one clock for parent and child: the child stamps
        # its own end, so a parent busy verifying another row does not
        # lengthen this run's wall time.
        self._t0 = time.monotonic()
        # Ctrl-C is deferred while forking: raised inside os.fork's at-fork
        # handlers (logging's lock release), its KeyboardInterrupt is printed
        # and swallowed, and the campaign would run on.  Deferred, it is
        # raised below, once this child is known and can be killed.
        deferred = _DeferSigint()
        pid = os.fork()
        if pid == 0:  # pragma: no cover - runs in the child, reported through the pipe
            os.close(read_fd)
            _child_main(fn, args, write_fd, self._log.fileno())
        self.pid = pid
        try:  # as the child does first thing: its group exists whichever of the two runs first
            os.setpgid(pid, pid)
        except (PermissionError, ProcessLookupError):
            pass
        os.close(write_fd)
        self.fd = read_fd
        os.set_blocking(read_fd, False)
        self._chunks: list[bytes] = []
        self._eof = False
        self._t_end = None  # the child's own end stamp, from its answer
        self.outcome: Outcome | None = None
        _LIVE.add(self)
        try:
            deferred.release()
        except BaseException:
            self.close()
            raise

    @property
    def deadline(self) -> float:
        return self._t0 + self.kill_after_s

    def poll(self) -> Outcome | None:
        """Read what the child wrote; reap it if it has ended or overrun its time."""
        if self.outcome is not None:
            return self.outcome
        self._read()
        ended = self._ended()
        for _ in range(20 if self._eof else 0):
            # The pipe closes when the child exits: reaping it is a matter of
            # microseconds, not worth another trip round the caller's loop.
            if ended:
                break
            time.sleep(0.002)
            ended = self._ended()
        if not ended:
            if time.monotonic() < self.deadline:
                return None
            self.kill()
            _, _, usage = os.wait4(self.pid, 0)
            self._finish(Outcome("timeout", message=f"killed after {self.kill_after_s:.3g} s"), usage)
            return self.outcome
        # The child has exited but is not reaped yet, so its process group still exists: whatever
        # it started and left behind (a solver's server, a pool not closed) is killed with it,
        # and cannot keep the answer's pipe open.
        self.kill()
        _, status, usage = os.wait4(self.pid, 0)
        self._drain()
        self._finish(self._decode(status), usage)
        return self.outcome

    def _read(self):
        """Read what the pipe holds now, without blocking."""
        while not self._eof:
            try:
                chunk = os.read(self.fd, 1 << 16)
            except BlockingIOError:
                break
            if not chunk:
                self._eof = True
            self._chunks.append(chunk)

    def _ended(self) -> bool:
        """Whether the child has exited, without reaping it (``WNOWAIT``)."""
        info = os.waitid(os.P_PID, self.pid, os.WEXITED | os.WNOHANG | os.WNOWAIT)
        return info is not None and info.si_pid == self.pid

    def wait(self) -> Outcome:
        """Block until the child ends or overruns; return its outcome.

        Meanwhile the pipes of the other live children are drained: a run that
        has finished writes its answer (megabytes of certificates) into a pipe
        of 64 KB, and would wait on it, past its deadline, while the harness
        waits here on a certificate checker.  Reaping them is left to whoever
        polls them.
        """
        while self.poll() is None:
            others = [c for c in list(_LIVE) if c is not self and c.outcome is None and not c._eof]
            fds = ([self.fd] if not self._eof else []) + [c.fd for c in others]
            select.select(fds, [], [], max(0.0, min(0.2, self.deadline - time.monotonic())))
            for c in others:
                c._read()
        return self.outcome

    def kill(self):
        """Kill the child and whatever it started (it leads its own process group)."""
        for kill in (os.killpg, os.kill):
            try:
                kill(self.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass

    def close(self):
        """Kill the child if still running and reap it (used on Ctrl-C)."""
        if self.outcome is None:
            self.kill()
            try:
                os.waitpid(self.pid, 0)
            except ChildProcessError:
                pass
            self.outcome = Outcome("error", message="interrupted")
            self._cleanup()

    def _drain(self):
        """Read the rest of the answer, for at most :data:`DRAIN_S` seconds: a process that
        escaped the child's group (``setsid``) may hold the pipe open for ever, and what the
        child wrote before it exited is in the pipe already."""
        end = time.monotonic() + DRAIN_S
        while not self._eof:
            left = end - time.monotonic()
            if left <= 0 or not select.select([self.fd], [], [], left)[0]:
                break
            try:
                chunk = os.read(self.fd, 1 << 16)
            except BlockingIOError:
                continue
            self._eof = not chunk
            self._chunks.append(chunk)

    def _decode(self, status) -> Outcome:
        data = b"".join(self._chunks)
        if os.WIFSIGNALED(status):
            sig = signal.Signals(os.WTERMSIG(status)).name
            return Outcome("crash", message=f"process killed by {sig}{self._tail()}")
        code = os.WEXITSTATUS(status)
        if not data:
            return Outcome("crash", message=f"process exited with code {code} before answering{self._tail()}")
        try:
            answer = json.loads(data)
        except ValueError:
            return Outcome("crash", message=f"process exited with code {code}, answer cut short{self._tail()}")
        self._t_end = answer.get("t_end")
        if answer.get("ok"):
            return Outcome("ok", value=answer["value"])
        return Outcome("error", message=answer.get("error", "") + self._tail())

    def _tail(self) -> str:
        self._log.seek(0)
        text = self._log.read().decode(errors="replace").strip()
        fatal = text.rfind("Fatal Python error")
        if fatal >= 0:
            # faulthandler's report: its head, the innermost frames first ("most recent call
            # first"), without the list of extension modules that ends it
            report = text[fatal:].split("\nExtension modules:", 1)[0].rstrip()
            cut = "\n  ..." if len(report) > TAIL_CHARS else ""
            return f"\n--- stderr (faulthandler) ---\n{report[:TAIL_CHARS]}{cut}"
        return f"\n--- stderr ---\n{text[-TAIL_CHARS:]}" if text else ""

    def _finish(self, outcome: Outcome, usage):
        end = self._t_end or time.monotonic()
        outcome.wall_s = end - self._t0
        # wait4's usage is the child's own CPU time, all its threads included.
        outcome.cpu_s = usage.ru_utime + usage.ru_stime
        self.outcome = outcome
        self._cleanup()

    def _cleanup(self):
        _LIVE.discard(self)
        os.close(self.fd)
        self._log.close()


class _DeferSigint:
    """Record SIGINT instead of raising it, until :meth:`release` (main thread only).

    A signal mask is not enough: Python runs its handlers in the main thread
    whichever thread the signal reaches (a Dask or tqdm thread, say), so only
    the handler itself can hold the KeyboardInterrupt back.  Off the main
    thread, no Python signal handler runs here and nothing is deferred.
    """

    def __init__(self):
        self.caught = None
        self.previous = None
        if threading.current_thread() is threading.main_thread():
            self.previous = signal.signal(signal.SIGINT, self._record)

    def _record(self, signum, frame):
        self.caught = (signum, frame)

    def release(self):
        """Restore the handler; if Ctrl-C came meanwhile, act on it now as it would have."""
        if self.previous is None:
            return
        previous, self.previous = self.previous, None
        signal.signal(signal.SIGINT, previous)
        if self.caught is None:
            return
        if callable(previous):
            previous(*self.caught)  # the default handler raises KeyboardInterrupt
        elif previous == signal.SIG_DFL:
            raise KeyboardInterrupt


def start(fn, args, kill_after_s: float) -> Child:
    """Fork a child running ``fn(*args)``, to be killed after ``kill_after_s`` seconds."""
    return Child(fn, args, kill_after_s)


def _one_blas_thread():
    """Runs are parallel processes (``-j N``): each gets one BLAS thread.

    OpenBLAS's own threads on the small matrices of these analyses only spin:
    with two runs on two cores, a 40x40 LU solve was measured 60 times slower
    with the default threads than with one (0.7 s against 12 ms to build the
    loop's LFR).
    """
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1)


def run_isolated(fn, args, kill_after_s: float) -> Outcome:
    """Run ``fn(*args)`` in a child process and wait for its :class:`Outcome`."""
    return start(fn, args, kill_after_s).wait()


def _child_main(fn, args, write_fd, log_fd):  # pragma: no cover - child side
    try:
        try:
            _child_setup(log_fd)
            answer = {"ok": True, "value": fn(*args), "t_end": time.monotonic()}
            data = json.dumps(answer).encode()
        except BaseException as exc:  # noqa: BLE001 - everything the function does is reported
            answer = {"ok": False, "error": f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}",
                      "t_end": time.monotonic()}
            data = json.dumps(answer, default=repr).encode()
        view = memoryview(data)
        while view:
            view = view[os.write(write_fd, view):]
    finally:
        os._exit(0)


def _child_setup(log_fd):  # pragma: no cover - child side
    os.setpgid(0, 0)  # own group: Ctrl-C reaches the harness, which kills us
    _one_blas_thread()
    _die_with_parent()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not the harness's handler: a run is killed, not interrupted
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except Exception:  # noqa: BLE001 - a replaced stream (pytest capture) may not flush
            pass
    os.dup2(log_fd, 1)
    os.dup2(log_fd, 2)
    # The parent's sys.stdout may be anything (a pytest capture, a tqdm wrapper):
    # the run's prints go to its log, whose tail ends up in the row's message.
    sys.stdout = os.fdopen(1, "w", buffering=1, closefd=False)
    sys.stderr = os.fdopen(2, "w", buffering=1, closefd=False)
    faulthandler.enable(file=sys.stderr)  # a segfault leaves its traceback in the row


def _die_with_parent():  # pragma: no cover - child side
    """Ask Linux to kill this child if the harness dies (no orphaned hangs)."""
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
        except OSError:
            pass
