"""A sweep on a Dask cluster (``--scheduler``)."""

from __future__ import annotations

from typing import Any

from ..errors import PycoError, printable
from .plan import SweepError, run_one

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


def _workers(client, seconds: float) -> int | None:
    """The number of workers the scheduler knows, or None if it does not answer within ``seconds``."""
    try:
        info = _within(seconds, client.scheduler_info)
    except Exception:
        return None
    workers = info.get("workers") if isinstance(info, dict) else None
    return len(workers) if isinstance(workers, dict) else None


def _run_dask(client, address, args, todo, out, keep, report, timeout):
    import time

    from dask.distributed import wait

    where = f"--scheduler {printable(str(address))}"
    resume = "the finished runs are in sweep.csv, run the sweep again to resume"
    futs = [client.submit(run_one, *args, spec, out, keep, pure=False) for spec in todo]
    pending = set(futs)
    # the sweep ends when this passes: only an answer naming a worker, or a result, moves it on
    alone_until = time.monotonic() + timeout
    none_left = False  # the scheduler said "no worker" since the last worker or result

    def budget() -> float:  # one call's bound: at most _CALL, and short once the deadline is near
        return min(_CALL, max(_POLL, alone_until - time.monotonic()))

    try:
        while pending:
            try:
                done, pending = _within(budget() + _POLL, wait, pending, timeout=_POLL, return_when="FIRST_COMPLETED")
            except (KeyboardInterrupt, PycoError):
                raise
            except Exception as exc:
                if not isinstance(exc, _NoAnswer) and "Timeout" not in type(exc).__name__:
                    raise
                done = set()
            for f in done:
                status = f.status
                if status == "cancelled":  # the client cancels every future when it loses the scheduler
                    gone = f"the connection to the scheduler was lost (client {client.status})"
                    raise SweepError(f"{where}: {gone}; {resume}")
                try:
                    if status == "finished":
                        row = _within(budget() + 1.0, f.result, timeout=budget())
                    elif status == "error":  # the task failed on the cluster (KilledWorker: the run killed its workers)
                        failure = _within(budget() + 1.0, f.exception, timeout=budget())
                        raise SweepError(
                            f"{where}: the sweep stopped ({type(failure).__name__}: "
                            f"{printable(_one_line(failure))[:200]}); {resume}"
                        )
                    else:  # reset since wait() saw it done (its data lost with its worker): wait again
                        pending.add(f)
                        continue
                except (_NoAnswer, TimeoutError):  # the result went with its worker: the summary is on disk
                    pending.add(f)
                    continue
                report(row)
                alone_until, none_left = time.monotonic() + timeout, False
            if client.status not in ("running", "connecting"):
                raise SweepError(f"{where}: the scheduler was lost (client {client.status}); {resume}")
            if pending:
                n = _workers(client, budget())
                if n:
                    alone_until, none_left = time.monotonic() + timeout, False
                none_left = none_left or n == 0
                if time.monotonic() > alone_until:
                    what = "no worker left" if none_left else "no answer from the scheduler"
                    raise SweepError(f"{where}: {what} for {timeout:g} s with {len(pending)} runs to do; {resume}")
    except (KeyboardInterrupt, PycoError):
        raise
    except Exception as exc:
        lost = client.status not in ("running",) or "cancelled" in type(exc).__name__.lower()
        why = (
            f"the connection to the scheduler was lost (client {client.status})"
            if lost
            else f"the sweep stopped ({type(exc).__name__}: {printable(_one_line(exc))[:200]})"
        )
        raise SweepError(f"{where}: {why}; {resume}") from None
    finally:
        try:
            _within(_CALL, client.cancel, [f for f in futs if not f.done()])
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
