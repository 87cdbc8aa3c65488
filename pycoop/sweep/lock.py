"""One sweep per directory at a time: an advisory lock on ``<out>/sweep.lock``.

The lock is ``pycoop.filelock.LockFile``: released by the kernel when the sweep exits (a killed
sweep leaves no stale lock) and not kept by its forked workers; the file holds the holder's pid,
which a refused sweep names.
"""
from ..filelock import LockFile

__all__ = ["SweepLocked", "acquire"]

LOCK_NAME = "sweep.lock"


class SweepLocked(ValueError):
    """Another process holds the sweep directory's lock; the message names its pid and the file."""


def acquire(out_dir):
    """Lock ``out_dir`` (created if missing) for this process, or raise SweepLocked.

    Returns
    -------
    LockFile
        The lock; call ``.release()`` when the sweep is done.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    lock = LockFile(out_dir / LOCK_NAME)
    if not lock.try_acquire():
        raise SweepLocked(f"out {str(out_dir)!r}: another sweep (pid {lock.holder()}) is writing into it "
                          f"({lock.path}); wait for it to finish or use another directory")
    return lock
