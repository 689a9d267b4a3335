"""A child process that ends when its parent process dies (`end_with_parent`): the sweep's
workers and the picture helper. It imports nothing of the model (a helper that calls it at its
start does not import the contact package before it needs it)."""
from __future__ import annotations

import os
import signal
import sys
import threading

PARENT_POLL_S = 0.5   # the watchdog's look at the parent process (fallback of the death signal)
PR_SET_PDEATHSIG = 1  # linux/prctl.h


def end_with_parent(parent=None, poll_s=PARENT_POLL_S):
    """Make this process end when its parent process dies: on Linux the kernel's parent-death
    signal (prctl PR_SET_PDEATHSIG = SIGKILL, through ctypes), and everywhere a daemon thread that
    polls os.getppid() every poll_s seconds and exits once the parent has gone (the process is
    re-parented). parent: the pid expected as parent (default: the current one); if the parent
    is already another one, it has died: exit at once. Returns the parent's pid watched."""
    parent = os.getppid() if parent is None else parent
    if sys.platform.startswith("linux"):
        try:
            import ctypes
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:    # the parent died before the signal was armed
        os._exit(1)
    if not any(t.name == "end-with-parent" for t in threading.enumerate()):
        def watch():
            import time
            while True:
                time.sleep(poll_s)
                if os.getppid() != parent:
                    os._exit(1)
        threading.Thread(target=watch, name="end-with-parent", daemon=True).start()
    return parent
