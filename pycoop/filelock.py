"""An advisory lock file: ``flock`` on it, the holder's pid written inside.

The kernel releases the lock when its holder exits, so a killed process leaves no stale lock. A
forked child closes its copy of every lock descriptor this process holds at once
(``os.register_at_fork``): a worker that outlives its parent never keeps the parent's lock (the
lock belongs to the open file, which the parent still has open).
"""
import fcntl
import os
import time
import weakref
from pathlib import Path

__all__ = ["LockFile"]

_held = weakref.WeakSet()


def _forget_in_child():
    for lock in list(_held):
        lock._close_copy()


os.register_at_fork(after_in_child=_forget_in_child)


class LockFile:
    """An exclusive lock on ``path`` (created if missing, never removed). Not reentrant."""

    def __init__(self, path):
        self.path = Path(path)
        self._fd = None

    def try_acquire(self):
        """Take the lock and write this process's pid into the file; False if another holds it."""
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            return False
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        self._fd = fd
        _held.add(self)
        return True

    def acquire(self, timeout, on_wait=None, poll=0.1):
        """Take the lock, waiting up to ``timeout`` seconds; ``on_wait(holder)`` is called once
        if it must wait. Raises TimeoutError naming the file and the holder's pid."""
        deadline = time.monotonic() + timeout
        waited = False
        while not self.try_acquire():
            if not waited and on_wait is not None:
                on_wait(self.holder())
            waited = True
            if time.monotonic() > deadline:
                raise TimeoutError(f"{self.path}: still held by pid {self.holder()} after {timeout:g} s")
            time.sleep(poll)
        return self

    def holder(self):
        """The pid the file names (text), or "unknown"."""
        try:
            with open(self.path, "rb") as fh:
                return fh.read(64).decode("ascii", "replace").strip() or "unknown"
        except OSError:
            return "unknown"

    def release(self):
        """Unlock and close (idempotent)."""
        if self._fd is not None:
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None
            _held.discard(self)

    def _close_copy(self):
        # a forked child's copy: closing it leaves the parent's lock held (unlocking would not)
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()

    def __del__(self):
        self.release()
