"""Run one function in a forked child process while the caller goes on.

The report's sensitivity runs half of its reruns this way on the second core
(:func:`pjreport.sensitivity.tornado`). Where fork is not available (Windows, macOS
default) the function simply runs at once, in process.
"""
from __future__ import annotations

import multiprocessing as mp
from typing import Any, Callable

TIMEOUT_S = 60.0  # the reruns take ~0.3 s; a child stuck this long (a lock inherited mid-use) is replaced by in-process work


def start(fn: Callable[..., Any], *args: Any) -> Callable[[], Any]:
    """Begin ``fn(*args)``; the returned function waits for and returns its result
    (re-raising its exception). The result must pickle."""
    if "fork" not in mp.get_all_start_methods():
        value = fn(*args)
        return lambda: value
    ctx = mp.get_context("fork")
    recv, send = ctx.Pipe(duplex=False)
    child = ctx.Process(target=_run, args=(send, fn, args), daemon=True)
    child.start()
    send.close()

    def wait() -> Any:
        try:
            if not recv.poll(TIMEOUT_S):
                child.kill()
                raise EOFError
            ok, value = recv.recv()
        except EOFError:  # the child died or hung without an answer: do the work here
            ok, value = None, None
        if ok is None:  # ... or its result does not pickle
            ok, value = True, fn(*args)
        child.join()
        recv.close()
        if not ok:
            raise value
        return value

    return wait


def _run(send, fn, args) -> None:
    try:
        value = fn(*args)
    except BaseException as exc:  # handed to the parent, which re-raises it
        value, ok = exc, False
    else:
        ok = True
    try:
        send.send((ok, value))  # pickles before writing: a failure leaves the pipe empty
    except Exception:
        send.send((None, None))  # the parent redoes the work in process
    finally:
        send.close()


def stop_worker(child, jobs, *others) -> None:
    """End a worker process that serves jobs from the pipe ``jobs``: send the stop marker
    (None), close the pipes, wait briefly, then kill it if it is still there."""
    try:
        jobs.send(None)
    except OSError:
        pass
    for conn in (jobs, *others):
        conn.close()
    child.join(timeout=5)
    if child.is_alive():
        child.kill()
