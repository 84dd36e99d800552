"""Run work in a forked child process while the caller goes on.

The report's sensitivity runs half of its reruns this way on the second core
(:func:`pjreport.sensitivity.tornado`). Where fork is not available (Windows, macOS
default) the work simply runs in process, when its results are asked for.
"""
from __future__ import annotations

import multiprocessing as mp
from typing import Any, Callable, Iterator

TIMEOUT_S = 60.0  # per message; a child stuck this long (a lock inherited mid-use) is replaced by in-process work


class Stream:
    """The values a generator function yields in a forked child, one :meth:`next` at a time.

    A value that does not pickle, or a child that dies or hangs, makes the parent run the
    generator itself from the start and skip what it already received; an exception
    raised in the child is re-raised by :meth:`next`."""

    def __init__(self, gen: Callable[..., Iterator[Any]], *args: Any):
        self.gen, self.args = gen, args
        self.received = 0
        self.local: Iterator[Any] | None = None
        self.recv = self.child = None
        if "fork" not in mp.get_all_start_methods():
            self.local = iter(gen(*args))
            return
        ctx = mp.get_context("fork")
        self.recv, send = ctx.Pipe(duplex=False)
        # not a daemon, so that it may fork in turn (the split sensitivity); :meth:`close` ends it
        self.child = ctx.Process(target=_produce, args=(send, gen, args))
        self.child.start()
        send.close()

    def next(self) -> Any:
        """The next value (StopIteration after the last)."""
        if self.local is None:
            kind, value = self._receive()
            if kind == "value":
                self.received += 1
                return value
            self._close()
            if kind == "error":
                raise value
            if kind == "end":
                raise StopIteration
            self.local = iter(self.gen(*self.args))  # "redo": the child could not hand its value over
            for _ in range(self.received):
                next(self.local)
        return next(self.local)

    def finish(self) -> None:
        """Wait for the child to end (values not asked for are dropped)."""
        while self.local is None and self.recv is not None and not self.recv.closed:
            try:
                self.next()
            except StopIteration:
                return

    def _receive(self) -> tuple[str, Any]:
        try:
            if not self.recv.poll(TIMEOUT_S):
                self.child.kill()
                raise EOFError
            return self.recv.recv()
        except EOFError:  # the child died or hung without an answer
            return "redo", None

    def _close(self) -> None:
        self.child.join()
        self.recv.close()

    def close(self) -> None:
        """Stop the child if it still runs (the caller gave up on the rest)."""
        if self.child is not None and not self.recv.closed:
            self.child.kill()
            self._close()


def start(fn: Callable[..., Any], *args: Any) -> Callable[[], Any]:
    """Begin ``fn(*args)`` in a child; the returned function waits for and returns its
    result (re-raising its exception). The result must pickle, else it is redone here."""
    stream = Stream(_once, fn, *args)

    def wait() -> Any:
        try:
            value = stream.next()
            stream.finish()
        finally:
            stream.close()
        return value

    return wait


def _once(fn: Callable[..., Any], *args: Any) -> Iterator[Any]:
    yield fn(*args)


def _produce(send, gen, args) -> None:
    try:
        for value in gen(*args):
            try:
                send.send(("value", value))  # pickles before writing: a failure leaves the pipe clean
            except Exception:
                send.send(("redo", None))
                return
        send.send(("end", None))
    except BaseException as exc:  # handed to the parent, which re-raises it
        try:
            send.send(("error", exc))
        except Exception:
            send.send(("redo", None))
    finally:
        send.close()
