"""The local worker processes of a sweep (``--jobs``)."""

from __future__ import annotations

import os
import signal

from .plan import RunSpec, _row, run_one

# --------------------------------------------------------------------------- local worker processes
# Each worker is a spawned process with its own pipe (no queue or lock shared between
# processes, so stopping them can never deadlock).  Workers ignore SIGINT (a Ctrl-C
# reaches the whole process group; the parent decides), turn SIGTERM/SIGHUP into
# SystemExit (the run unwinds: FMU freed, temporary files removed) and get SIGTERM
# when their parent dies (Linux PR_SET_PDEATHSIG), also when it is SIGKILLed.

_STOP_SIGNALS = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n))


def _exit_on_signal(signum, frame):
    raise SystemExit(128 + signum)


def _die_with_parent(parent: int) -> None:
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGTERM, 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        pass
    if os.getppid() != parent:  # the parent died before the line above
        raise SystemExit(0)


def _worker_main(conn, parent: int) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for name in ("SIGTERM", "SIGHUP"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), _exit_on_signal)
    _die_with_parent(parent)
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            break
        if task is None:
            break
        conn.send(run_one(*task))
    # done: a SIGTERM from here on is the default action (an exception raised into the
    # interpreter's shutdown would print "Exception ignored in: <module 'threading'>")
    for name in ("SIGTERM", "SIGHUP"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), signal.SIG_DFL)


class _Worker:
    def __init__(self, ctx):
        parent_conn, child_conn = ctx.Pipe()
        self.conn = parent_conn
        self.proc = ctx.Process(target=_worker_main, args=(child_conn, os.getpid()), daemon=True)
        self.spec: RunSpec | None = None
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)  # inherited: ignored from its first instruction
        # a SIGTERM/SIGHUP while the child starts is handled once it has: a stop that interrupted the parent
        # between the spawn and its handing over of the child's setup would leave the child reading a
        # closed pipe ("EOFError: Ran out of input" on the terminal)
        came: list[int] = []
        later = [s for s in _STOP_SIGNALS if s != signal.SIGINT]
        deferred = {s: signal.signal(s, lambda signum, frame: came.append(signum)) for s in later}
        try:
            self.proc.start()
        finally:
            signal.signal(signal.SIGINT, previous)
            for s, handler in deferred.items():
                signal.signal(s, handler)
            for s in came:
                os.kill(os.getpid(), s)
        child_conn.close()


def _stop(workers, grace: float = 3.0) -> None:
    """SIGTERM every worker, wait up to ``grace`` s, then SIGKILL what is left."""
    import time

    for w in workers:
        if w.proc.is_alive():
            w.proc.terminate()
    deadline = time.monotonic() + grace
    for w in workers:
        w.proc.join(max(0.0, deadline - time.monotonic()))
    for w in workers:
        if w.proc.is_alive():
            w.proc.kill()
            w.proc.join()
        w.conn.close()


def _run_pool(jobs, args, todo, out, keep, report, finish):
    import multiprocessing
    from multiprocessing.connection import wait

    ctx = multiprocessing.get_context("spawn")
    pending = list(reversed(todo))
    workers: list[_Worker] = []

    def assign(w):
        if pending:
            w.spec = pending.pop()
            w.conn.send((*args, w.spec, out, keep))
        else:
            w.spec = None

    def at_once(signum, frame):  # a second interrupt: stop now
        for w in workers:
            if w.proc.is_alive():
                w.proc.kill()
        try:
            finish()
        finally:
            os._exit(130)

    try:
        for _ in range(min(jobs, len(todo))):
            w = _Worker(ctx)
            workers.append(w)
            assign(w)
        while any(w.spec is not None for w in workers):
            busy = {w.conn: w for w in workers if w.spec is not None}
            for conn in wait(list(busy)):
                w = busy[conn]
                spec = w.spec
                assert spec is not None  # busy
                try:
                    row = w.conn.recv()
                except (EOFError, OSError):  # the worker died (a crash in native code, killed)
                    w.proc.join(1.0)
                    row = _row(
                        {"run_id": spec.run_id, **dict(spec.values)},
                        {
                            "stop_reason": "error",
                            "error": {"message": f"worker process died (exit code {w.proc.exitcode})"},
                        },
                    )
                    workers.remove(w)
                    w.conn.close()
                    report(row)
                    w = _Worker(ctx)
                    workers.append(w)
                    assign(w)
                    continue
                report(row)
                assign(w)
    except BaseException:
        previous = {s: signal.signal(s, at_once) for s in _STOP_SIGNALS}
        try:
            finish()  # first, so that even a second interrupt leaves the table
            _stop(workers)
        finally:
            for s, h in previous.items():
                signal.signal(s, h)
        raise
    for w in workers:
        try:
            w.conn.send(None)
        except OSError:
            pass
    import time

    deadline = time.monotonic() + 5.0  # they leave by themselves; SIGTERM only those that hang
    for w in workers:
        w.proc.join(max(0.0, deadline - time.monotonic()))
    _stop(workers)
