"""A sweep on a Dask cluster (``--scheduler``)."""

from __future__ import annotations

from typing import Any

from ..errors import PycoError, printable
from .plan import SweepError, _row, run_one

# --------------------------------------------------------------------------- Dask
# Every Dask fault ends in one line within about ``timeout`` s: an address that refuses at
# once (checked with a plain TCP connect before Dask retries it for ``timeout``), one that
# never answers, no worker, the last worker lost mid-sweep (the futures would wait for a new
# one for ever), the scheduler lost or silent.  Dask's own loggers are silenced while pyco talks
# to the cluster: their tracebacks (an asyncio CancelledError when the scheduler goes) are noise
# beside pyco's line, and every finished run is in sweep.csv whatever ended the sweep.
#
# While the sweep waits for results, no call to Dask may block without a bound: each runs in a
# daemon thread joined with a timeout (:func:`_within`).  Dask itself waits for ever in places:
# a future reported finished whose worker dies before its result is gathered is reset to pending
# and ``result()`` (or, once the scheduler reports the data lost, ``exception()``) waits for a
# recompute that no worker will run; an ``identity`` query to a scheduler that stops answering
# (stopped, swapped out, its host gone) never returns.  The "no worker for ``timeout``" rule is a
# monotonic deadline that only an answer with a worker, or a result, moves on.

#: how often the sweep looks for workers while it waits for results, in s
_POLL = 0.5

#: the longest one call to Dask may take while the sweep waits for results, in s
_CALL = 5.0


class _NoAnswer(Exception):
    """A call to Dask did not return within its bound."""


def _within(seconds: float, call, *args, **kwargs):
    """``call(*args, **kwargs)`` in a daemon thread: its value or exception, or :class:`_NoAnswer` after ``seconds``."""
    import threading

    box: dict[str, Any] = {}

    def target():
        try:
            box["value"] = call(*args, **kwargs)
        except BaseException as exc:  # handed to the caller (a thread's own traceback would be noise)
            box["error"] = exc

    t = threading.Thread(target=target, daemon=True, name="pyco-dask-call")
    t.start()
    t.join(max(0.0, seconds))
    if t.is_alive():
        raise _NoAnswer(f"no answer within {seconds:g} s")
    if "error" in box:
        raise box["error"]
    return box.get("value")


def _quiet_dask_logs() -> None:
    import logging

    silent = logging.CRITICAL + 1
    roots = ("distributed", "tornado", "asyncio")
    names = [n for n in list(logging.root.manager.loggerDict) if n.split(".")[0] in roots]
    for name in (*roots, *names):
        logger = logging.getLogger(name)
        logger.setLevel(silent)
        for handler in logger.handlers:
            handler.setLevel(silent)


def _refused_at_once(address: str, timeout: float) -> str | None:
    """Why a ``tcp://HOST:PORT`` address refuses a plain connection at once, or None (it may be a scheduler)."""
    import socket
    from urllib.parse import urlsplit

    if not address.startswith("tcp://"):
        return None
    try:
        parts = urlsplit(address)
        host, port = parts.hostname, parts.port
    except ValueError:
        return None
    if not host or port is None:
        return None
    try:
        with socket.create_connection((host, port), timeout=min(timeout, 5.0)):
            return None
    except ConnectionRefusedError:
        return "connection refused"
    except socket.gaierror as exc:
        return f"unknown host ({exc.strerror or exc})"
    except OSError:  # a timeout, an unreachable network: let Dask try for the whole timeout
        return None


def _connect_dask(address, timeout):
    """A Dask client with at least one worker, or one line (exit 2) -- before the sweep makes anything."""
    try:
        import dask.distributed  # noqa: F401
    except ImportError:
        raise PycoError("--scheduler needs dask.distributed: pip install 'pyco[distributed]'") from None
    _quiet_dask_logs()
    why = _refused_at_once(str(address), timeout)
    if why:
        raise PycoError(f"--scheduler {printable(str(address))}: cannot connect ({why})")
    client = _connect(address, timeout)
    try:
        client.wait_for_workers(1, timeout=timeout)
    except Exception:
        _close_quietly(client)
        raise PycoError(f"--scheduler {printable(str(address))}: no worker joined within {timeout:g} s") from None
    except BaseException:
        _close_quietly(client)
        raise
    return client


class _Heartbeats:
    """Which workers answer: one whose heartbeat (the scheduler's ``last_seen``) has not moved for
    ``timeout`` s is silent (stopped with SIGSTOP, hung in C holding the GIL, cut off by the network),
    although the scheduler still lists it (it drops a worker only after minutes)."""

    def __init__(self, timeout: float):
        self.timeout = timeout
        self.moved: dict[str, tuple[Any, float]] = {}  # worker -> (its last_seen, when that last changed)

    def read(self, info) -> tuple[list[str], list[str], float | None]:
        """``(live, silent, when the last live heartbeat moved)`` from a ``scheduler_info`` answer."""
        import time

        now = time.monotonic()
        workers = info.get("workers") if isinstance(info, dict) else None
        live: list[str] = []
        silent: list[str] = []
        latest = None
        for addr, w in (workers or {}).items():
            beat = w.get("last_seen") if isinstance(w, dict) else None
            before = self.moved.get(addr)
            if beat is None or before is None or before[0] != beat:  # no heartbeat known: taken as alive
                self.moved[addr] = (beat, now)
            when = self.moved[addr][1]
            (live if now - when <= self.timeout else silent).append(addr)
            latest = when if latest is None else max(latest, when)
        return live, silent, latest if live else None


def _run_dask(client, address, args, todo, out, keep, report, timeout, recover=None, done_before=0):
    """Run ``todo`` on the cluster; ``report`` each row; a :class:`SweepError` after ``timeout`` s without
    a live worker.  ``recover(spec)`` reads a point's row from its summary on disk (a result whose worker
    went silent before it was gathered), or None; ``done_before``: the runs finished by an earlier start."""
    sweep = _DaskSweep(client, address, args, out, keep, report, timeout, recover)
    sweep.done_before = done_before
    sweep.run(todo)


#: how often a point is moved off a worker that went silent before it is reported failed
MAX_MOVES = 2


def _failed(message: str) -> dict:
    return {"stop_reason": "error", "error": {"message": message}}


class _DaskSweep:
    def __init__(self, client, address, args, out, keep, report, timeout, recover):
        import time

        self.client, self.args, self.out, self.keep, self.report = client, args, out, keep, report
        self.timeout, self.recover = timeout, recover
        self.where = f"--scheduler {printable(str(address))}"
        self.finished = 0  # runs reported (with those done before, the rows sweep.csv will hold)
        self.done_before = 0
        self.spec_of: dict[Any, Any] = {}  # future -> its point
        self.moves: dict[str, int] = {}  # point -> how often it was moved off a silent worker
        self.beats = _Heartbeats(timeout)
        # the sweep ends when this passes: only a live worker's heartbeat, or a result, moves it on
        self.alone_until = time.monotonic() + timeout
        self.none_left = False  # the scheduler said "no worker" since the last worker or result
        self.silent: list[str] = []

    def submit(self, spec, workers=None):
        f = self.client.submit(run_one, *self.args, spec, self.out, self.keep, pure=False, workers=workers)
        self.spec_of[f] = spec
        return f

    def budget(self) -> float:  # one call's bound: at most _CALL, and short once the deadline is near
        import time

        return min(_CALL, max(_POLL, self.alone_until - time.monotonic()))

    def stop(self, why: str) -> SweepError:
        kept = "the finished runs are in sweep.csv" if self.finished + self.done_before else "no run had finished"
        return SweepError(f"{self.where}: {why}; {kept}, run the sweep again to resume")

    def run(self, todo) -> None:
        from dask.distributed import wait

        pending = {self.submit(spec) for spec in todo}
        try:
            while pending:
                done, pending = self.wait_some(wait, pending)
                for f in done:
                    self.collect(f, pending)
                if self.client.status not in ("running", "connecting"):
                    raise self.stop(f"the scheduler was lost (client {self.client.status})")
                if pending:
                    self.look(pending)
        except (KeyboardInterrupt, PycoError):
            raise
        except Exception as exc:
            lost = self.client.status not in ("running",) or "cancelled" in type(exc).__name__.lower()
            raise self.stop(
                f"the connection to the scheduler was lost (client {self.client.status})"
                if lost
                else f"the sweep stopped ({type(exc).__name__}: {printable(_one_line(exc))[:200]})"
            ) from None
        finally:
            try:
                _within(_CALL, self.client.cancel, [f for f in self.spec_of if not f.done()])
            except Exception:
                pass

    def wait_some(self, wait, pending) -> tuple[set, set]:
        """``(done, pending)`` after at most about :data:`_POLL` s (none done if Dask did not answer)."""
        try:
            return _within(self.budget() + _POLL, wait, pending, timeout=_POLL, return_when="FIRST_COMPLETED")
        except (KeyboardInterrupt, PycoError):
            raise
        except Exception as exc:
            if not isinstance(exc, _NoAnswer) and "Timeout" not in type(exc).__name__:
                raise
            return set(), pending

    def collect(self, f, pending) -> None:
        """A future ``wait`` saw done: its row reported, or ``f`` back in ``pending``."""
        import time

        status = f.status
        if status == "cancelled":  # the client cancels every future when it loses the scheduler
            raise self.stop(f"the connection to the scheduler was lost (client {self.client.status})")
        try:
            if status == "finished":
                row = _within(self.budget() + 1.0, f.result, timeout=self.budget())
            elif status == "error":  # the task failed on the cluster (KilledWorker: the run killed its workers)
                failure = _within(self.budget() + 1.0, f.exception, timeout=self.budget())
                raise self.stop(f"the sweep stopped ({type(failure).__name__}: {printable(_one_line(failure))[:200]})")
            else:  # reset since wait() saw it done (its data lost with its worker): wait again
                pending.add(f)
                return
        except (_NoAnswer, TimeoutError):  # the result went with its worker: the summary is on disk
            row = self.recover(self.spec_of[f]) if self.recover else None
            if row is None:
                pending.add(f)
                return
        self.report(row)
        self.finished += 1
        self.alone_until, self.none_left = time.monotonic() + self.timeout, False

    def look(self, pending) -> None:
        """Ask the scheduler for its workers; move points off silent ones; stop once none answers."""
        import time

        try:
            info = _within(self.budget(), self.client.scheduler_info)
        except Exception:
            info = None
        if info is not None:
            live, self.silent, latest = self.beats.read(info)
            if latest is not None:
                self.alone_until, self.none_left = max(self.alone_until, latest + self.timeout), False
            self.none_left = self.none_left or not (live or self.silent)
            if live and self.silent:
                self.move_off(pending, live)
        if time.monotonic() > self.alone_until:
            what = (
                f"no worker answering ({len(self.silent)} silent: stopped, hung or cut off)"
                if self.silent
                else "no worker left"
                if self.none_left
                else "no answer from the scheduler"
            )
            raise self.stop(f"{what} for {self.timeout:g} s with {len(pending)} runs to do")

    def move_off(self, pending, live) -> None:
        """Submit again, to the live workers, the points running on silent ones (each at most :data:`MAX_MOVES`)."""
        try:
            running = _within(_CALL, self.client.processing, workers=self.silent)
        except Exception:
            return
        keys = {k for ks in (running or {}).values() for k in ks}
        for f in [f for f in pending if f.key in keys]:
            spec = self.spec_of[f]
            self.moves[spec.run_id] = self.moves.get(spec.run_id, 0) + 1
            pending.discard(f)
            if self.moves[spec.run_id] > MAX_MOVES:  # it silences every worker it runs on: failed
                why = f"its worker stopped answering, {MAX_MOVES + 1} times (on {', '.join(self.silent)})"
                self.report(_row({"run_id": spec.run_id, **dict(spec.values)}, _failed(why)))
                self.finished += 1
            else:
                pending.add(self.submit(spec, workers=live))
            try:
                _within(_CALL, self.client.cancel, [f])
            except Exception:
                pass


def _connect(address, timeout):
    """A Dask client, or one line within about ``timeout`` s (an address that is not a scheduler)."""
    import threading

    from dask.distributed import Client

    box: dict[str, Any] = {}

    def connect():
        try:
            box["client"] = Client(address, timeout=f"{timeout}s")
        except Exception as exc:  # malformed address, refused, not a scheduler, timeout
            box["error"] = exc

    t = threading.Thread(target=connect, daemon=True, name="pyco-dask-connect")
    t.start()
    t.join(timeout + 2.0)
    where = f"--scheduler {printable(str(address))}"
    if "client" in box:
        return box["client"]
    if t.is_alive():
        raise PycoError(f"{where}: no answer as a Dask scheduler within {timeout:g} s")
    exc = box.get("error")
    raise PycoError(f"{where}: cannot connect ({type(exc).__name__}: {printable(_one_line(exc))[:300]})")


def _one_line(exc) -> str:
    return " ".join(str(exc).split())


def _close_quietly(client) -> None:
    try:
        _within(_CALL + 1.0, client.close, timeout=_CALL)
    except Exception:
        pass
