"""One sweep per directory at a time: an advisory lock on ``<out>/sweep.lock``.

The lock is ``flock`` on the file (released by the kernel when the holder exits, so a killed
sweep leaves no stale lock); the file holds the holder's pid, which a refused sweep names.
"""
import fcntl
import os

__all__ = ["SweepLocked", "acquire"]

LOCK_NAME = "sweep.lock"


class SweepLocked(ValueError):
    """Another process holds the sweep directory's lock; the message names its pid and the file."""


class _Lock:
    def __init__(self, path, fd):
        self.path, self._fd = path, fd

    def release(self):
        """Unlock and close (idempotent)."""
        if self._fd is not None:
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None

    def __del__(self):
        self.release()


def acquire(out_dir):
    """Lock ``out_dir`` (created if missing) for this process, or raise SweepLocked.

    Returns
    -------
    object
        The lock; call ``.release()`` when the sweep is done.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / LOCK_NAME
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        try:
            holder = os.pread(fd, 64, 0).decode("ascii", "replace").strip() or "unknown"
        finally:
            os.close(fd)
        raise SweepLocked(f"out {str(out_dir)!r}: another sweep (pid {holder}) is writing into it ({path}); "
                          "wait for it to finish or use another directory") from None
    os.ftruncate(fd, 0)
    os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
    return _Lock(path, fd)
