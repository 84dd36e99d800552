"""A forked process that starts WeasyPrint while the results are computed, then lays out the PDF.

Importing WeasyPrint and setting up Pango and fontconfig take about 0.7 s of a single
core. ``pjreport build`` starts this worker before it computes, so that start-up runs on
the second core while the first computes; when the page is ready the worker lays it out
(:func:`pjreport.render.render_pdf`) and asks the parent for each lazily drawn figure.
Without fork (Windows, macOS default), or if the worker dies, the PDF is laid out in
process, with the same result.
"""
from __future__ import annotations

import datetime as dt
import multiprocessing as mp
from pathlib import Path
from typing import Any, Callable

from pjreport.background import stop_worker

TIMEOUT_S = 600.0  # a worker silent this long is replaced by in-process layout


class PdfWorker:
    """``with PdfWorker() as w: ... w.render_pdf(...)``; the arguments are those of
    :func:`pjreport.render.render_pdf`."""

    def __init__(self) -> None:
        self.conn = self.child = None
        if "fork" in mp.get_all_start_methods():
            ctx = mp.get_context("fork")
            self.conn, child_end = ctx.Pipe(duplex=True)
            self.child = ctx.Process(target=_serve, args=(child_end,), daemon=True)
            self.child.start()
            child_end.close()

    def __enter__(self) -> "PdfWorker":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def close(self) -> None:
        if self.child is not None:
            stop_worker(self.child, self.conn)
            self.child = None

    def render_pdf(self, html_text: str, base_dir: Path, allowed: list[Path],
                   files: list[tuple[str, bytes, str, str]] = (), when: dt.datetime | None = None,
                   figures: Callable[[str], str] | None = None) -> bytes:
        from pjreport.render import render_pdf

        args = (html_text, base_dir, allowed, list(files), when)
        if self.child is None:
            return render_pdf(*args, figures=figures)
        try:
            self.conn.send(("job", args, figures is not None))
            return self._answer_until_done(figures)
        except _WorkerLost:
            self.close()
            return render_pdf(*args, figures=figures)

    def _answer_until_done(self, figures: Callable[[str], str] | None) -> bytes:
        failure: BaseException | None = None  # what figures() raised: the real cause of the worker's error
        while True:
            kind, value = self._receive()
            if kind == "figure":
                try:
                    self.conn.send(("figure", str(figures(value))))
                except BaseException as exc:
                    failure = exc
                    self.conn.send(("no figure", None))
            elif kind == "pdf":
                return value
            else:  # "error"
                raise failure if failure is not None else value

    def _receive(self) -> tuple[str, Any]:
        try:
            if not self.conn.poll(TIMEOUT_S):
                raise _WorkerLost
            return self.conn.recv()
        except (EOFError, OSError):
            raise _WorkerLost from None


class _WorkerLost(Exception):
    pass


def _serve(conn) -> None:
    from pjreport.report import warm_up_weasyprint
    from pjreport.render import render_pdf

    warm_up_weasyprint()
    while True:
        try:
            job = conn.recv()
        except EOFError:
            return
        if job is None:
            return
        _, args, wants_figures = job

        def figure(name: str) -> str:
            conn.send(("figure", name))
            kind, markup = conn.recv()
            if kind != "figure":
                raise RuntimeError(f"figure {name} failed in the parent process")
            return markup

        try:
            conn.send(("pdf", render_pdf(*args, figures=figure if wants_figures else None)))
        except BaseException as exc:
            try:
                conn.send(("error", exc))
            except Exception:  # the error does not pickle
                conn.send(("error", RuntimeError(f"PDF layout failed: {exc!r}")))
