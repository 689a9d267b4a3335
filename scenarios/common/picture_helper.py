"""A second process that draws a command's pictures while the command computes.

scenarios.nominal integrates on one core; the machine's second core would idle meanwhile. A
`PictureHelper` is one child process (multiprocessing, start method `START_METHOD`) that imports
Matplotlib, builds its own copy of the model for the static snapshot and draws what it is sent:
the static snapshot (`submit_snapshot`) while the parent integrates, some of the figures
(`submit_figures`) while the parent draws the others. It returns every file as bytes; it never
writes a file: the parent writes them all through scenarios.common.safe_write, so the interrupt
clean-up (its manifest of the files this run wrote) stays complete.

The helper's model needs the compiled contact kernels (numba, cached on disk). The parent sends
the snapshot job once its own model is built and its static equilibrium solved: the kernels are
compiled and in the cache by then, and the helper loads them from there. (With a cold cache, a
helper that built its model at once compiled the same kernels at the same time as its parent:
twice the compile's CPU, on the core the parent compiles on, and two processes writing one
cache.) `compiles` gives the number of numba compiles in the helper: 0 when it was so used.

Failure is never fatal: a helper that cannot start, dies, answers with an error or does not
answer within `WAIT_S` gives None for that job (the parent then draws it itself) and says so
once on stderr. The helper ignores Ctrl-C (the parent's interrupt handler terminates it with
the other child processes), ends when its parent dies (parent-death signal and a watchdog, as
the sweep's workers) and is terminated by `close`.
"""
from __future__ import annotations

import os
import signal
import sys
import threading
import time

START_METHOD = "spawn"   # a fresh interpreter, first answer about 0.1-0.2 s after the start (the
#                          forkserver's is as slow for one process, and its children are the
#                          server's, so their parent-death signal would watch the server; fork:
#                          unsafe with Exudyn's and numba's threads). benchmarks/README.md
WAIT_S = 600.0           # a job not answered within this time counts as failed
POLL_S = 0.05            # the wait's look at the helper's liveness


def core_free(margin=0.5):
    """True if a helper process would run on a core that is free: at least two cores usable by
    this process and a 1-minute load average at least `margin` cores below their number. (With
    every core busy, the helper's own start-up, Matplotlib import and model build would only be
    added to the command's work: the scheduler gives the command no second core.)"""
    try:
        n = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        n = os.cpu_count() or 1
    if n < 2:
        return False
    try:
        return os.getloadavg()[0] <= n - margin
    except OSError:     # no load average on this system
        return True


class PictureHelper:
    """One helper process; jobs are answered in the order they were submitted."""

    def __init__(self, start_method=None):
        import multiprocessing as mp
        self.failed = None        # why the helper is not used any more (None: it works)
        self._replies = {}
        self._next = 0
        self.proc = None
        if mp.parent_process() is not None:   # a worker of a pool: the cores are taken already
            self.failed, self._said = "this process is a worker process itself", True
            return
        try:
            ctx = mp.get_context(start_method or START_METHOD)
            jobs_r, self._jobs = ctx.Pipe(duplex=False)
            self._answers, answers_w = ctx.Pipe(duplex=False)
            self.proc = ctx.Process(target=_serve, args=(jobs_r, answers_w, os.getpid()),
                                    name="picture-helper", daemon=True)
            # the helper starts with SIGINT blocked (a Ctrl-C in its first milliseconds must not
            # print a traceback from it); the parent's own SIGINT stays pending meanwhile and
            # is handled as soon as it is unblocked
            old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
            try:
                self.proc.start()
            finally:
                signal.pthread_sigmask(signal.SIG_SETMASK, old)
            jobs_r.close()
            answers_w.close()
        except Exception as err:  # noqa: BLE001 - no helper: the parent draws everything
            self._fail(f"it could not start ({type(err).__name__}: {err})")

    # -- jobs ----------------------------------------------------------------------------------
    def submit(self, kind, **kw):
        """Send job `kind` (see _JOBS) with its arguments; returns its ticket (None if the helper
        has failed). Sending does not wait for the helper to be free: it has a receiving thread."""
        if self.failed:
            return None
        ticket = self._next
        self._next += 1
        try:
            self._jobs.send((ticket, kind, kw))
        except Exception as err:  # noqa: BLE001 - a dead helper: the parent draws this
            self._fail(f"sending it a job failed ({type(err).__name__}: {err})")
            return None
        return ticket

    def submit_snapshot(self, params, speed, load, rig, **kw):
        """The static snapshot's files ({name: bytes}, scene.static_snapshot_files) of the model
        BogieModel(params, speed, load, rig) at its static equilibrium, which the helper computes
        itself: `result` gives (q_static, files) for the parent to check its q_static against.
        Send it after this process has built the same model and solved its static equilibrium:
        the helper then loads the compiled kernels from numba's cache instead of compiling them."""
        return self.submit("snapshot", params=params, speed=speed, load=load, rig=rig, kw=kw)

    def submit_figures(self, names, result, spectra, title="", **kw):
        """The figures `names` (model.postprocess.figure_pngs): `result` gives {name: PNG bytes}.
        Only the arrays the figures read of result (t, q, qtt) are sent."""
        slim = {k: result[k] for k in ("t", "q", "qtt")}
        return self.submit("figures", names=list(names), result=slim, spectra=spectra,
                           title=title, **kw)

    def compiles(self):
        """The number of numba compiles (functions compiled, not loaded from the cache) in the
        helper so far, after the jobs sent before (None if the helper has failed)."""
        return self.result(self.submit("compiles"))

    def done(self, ticket):
        """True once job `ticket` is answered (or the helper has failed), without waiting."""
        self._read(ticket, 0.0)
        return ticket is None or ticket in self._replies or bool(self.failed)

    def result(self, ticket):
        """The answer to job `ticket`, or None if the helper failed (said once on stderr)."""
        if ticket is None:
            return None
        self._read(ticket, WAIT_S)
        return self._replies.pop(ticket, None)

    def _read(self, ticket, wait_s):
        """Read the answers that came until job `ticket`'s is in, at most wait_s seconds."""
        if ticket is None:
            return
        t_end = time.monotonic() + wait_s
        while ticket not in self._replies and not self.failed:
            try:
                ready = self._answers.poll(min(POLL_S, wait_s))
                if ready:
                    got, ok, value = self._answers.recv()
                    if not ok:   # this job failed in the helper; the others may still work
                        self._replies[got] = None
                        self.note(f"a job failed in it ({value})")
                    else:
                        self._replies[got] = value
                elif not self.proc.is_alive():
                    self._fail(f"it ended (exit code {self.proc.exitcode})")
                elif time.monotonic() >= t_end:
                    if wait_s > 0:
                        self._fail(f"it did not answer within {wait_s:g} s")
                    return
            except (EOFError, OSError) as err:
                self._fail(f"it ended ({type(err).__name__})")

    def close(self):
        """End the helper (it is terminated, not asked: every answer needed has been read)."""
        p = self.proc
        if p is not None and p.pid is not None:
            if p.is_alive():
                p.terminate()
            p.join(2.0)
            if p.is_alive():
                p.kill()
                p.join(2.0)
        for c in (getattr(self, "_jobs", None), getattr(self, "_answers", None)):
            if c is not None:
                c.close()
        self.proc = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- failures ------------------------------------------------------------------------------
    def _fail(self, why):
        if not self.failed:
            self.failed = why
            self.note(why)

    def note(self, why):
        """Say once on stderr why the helper is not used (this process draws instead)."""
        if not getattr(self, "_said", False):
            self._said = True
            why = " ".join(str(why).split())
            why = why if len(why) <= 300 else why[:297] + "..."
            print(f"note: the picture helper process is not used ({why}); this process draws "
                  f"its pictures instead", file=sys.stderr, flush=True)


# ----------------------------------------------------------------------------------------------
# the helper's side

def _warm():
    """Import Matplotlib's pyplot and draw one small figure (fonts and the Agg renderer loaded):
    the figures sent later start at once."""
    import io
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(2, 1))
    ax.plot([0, 1], [0, 1], label="x")
    ax.set_yscale("log")
    ax.legend()
    ax.set_title("warm-up")
    fig.savefig(io.BytesIO(), format="png", dpi=50)
    plt.close(fig)


_compiles = []   # one entry per numba compile in this process, once _count_compiles has run


def _count_compiles():
    """Count numba's compiles in this process from now on (numba's event API: a compile is a
    function compiled, not one loaded from the on-disk cache). Called by the jobs that import
    the model (numba), before they import it."""
    if getattr(_count_compiles, "done", False):
        return
    from numba.core import event

    class Counter(event.Listener):
        def on_start(self, ev):
            _compiles.append(getattr(ev.data.get("dispatcher"), "__name__", "?"))

        def on_end(self, ev):
            pass
    event.register("numba:compile", Counter())
    _count_compiles.done = True


def _snapshot(params, speed, load, rig, kw):
    _count_compiles()
    from model.bogie import BogieModel
    from model.statics import ode2_rhs
    from scenarios.common import scene
    import numpy as np
    model = BogieModel(params, speed_kmh=speed, load_t=load, rig=rig)
    q_static = model.static_equilibrium()
    ode2_rhs(model, q_static, np.zeros_like(q_static))   # as the parent does before integrating
    return q_static, scene.static_snapshot_files(scene.Scene(model, q_static), **kw)


def _figures(names, result, spectra, title="", **kw):
    _count_compiles()
    from model import postprocess as pp
    return dict(pp.figure_pngs(result, spectra, title, names=names, **kw))


_JOBS = {"ping": os.getpid, "warm": _warm, "snapshot": _snapshot, "figures": _figures,
         "compiles": lambda: len(_compiles)}


def _serve(jobs, answers, parent):
    """The helper's main: jobs in order, each answered (ticket, True, value) or (ticket, False,
    error text). A receiving thread reads the jobs as they come and a sending thread sends the
    answers, so neither side waits for the other to be free (a parent busy drawing does not stall
    the helper, nor the other way round)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)      # Ctrl-C is the parent's to handle
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    from scenarios.common.parent_death import end_with_parent   # imports no model (contact)
    end_with_parent(parent)
    import queue
    todo, done = queue.Queue(), queue.Queue()

    def receive():
        try:
            while True:
                todo.put(jobs.recv())
        except (EOFError, OSError):
            todo.put(None)

    def send():
        while True:
            item = done.get()
            if item is None:
                return
            try:
                answers.send(item)
            except (OSError, ValueError):
                os._exit(1)

    threading.Thread(target=receive, daemon=True).start()
    sender = threading.Thread(target=send, daemon=True)
    sender.start()
    while True:
        job = todo.get()
        if job is None:
            break
        ticket, kind, kw = job
        try:
            value = _JOBS[kind](**kw)
        except Exception as err:  # noqa: BLE001 - reported to the parent, which draws it itself
            done.put((ticket, False, f"{kind}: {type(err).__name__}: {err}"))
        else:
            if kind != "warm":
                done.put((ticket, True, value))
    done.put(None)
    sender.join()
