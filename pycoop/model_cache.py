"""Model folders built atomically under a lock, and checked before their library loads.

A model folder (in the cache, ``pycoop.build.cache_folder``, or one given with ``out``) is
complete when its manifest reads (``pycoop._library.read_manifest``), names the expected content
hash, and records the size and SHA-256 of its library, which the file on disk has.
``cached_library(folder, digest, write)`` returns the folder's ModelLibrary, first building it
when it is missing, incomplete or does not load; ``build(folder, write)`` (re)builds it:

- under an exclusive lock on the file ``.<folder name>.lock`` beside the folder
  (``pycoop.filelock``: the kernel releases it when its holder dies); a second process waits
  for it (at most BUILD_WAIT seconds), then finds the folder complete and loads it;
- into a temporary folder ``.<folder name>.tmp-<pid>`` beside it, renamed into place once its
  library is compiled and recorded: the folder is never seen half-written, and a build killed at
  any point leaves only a temporary folder, which the next build removes.
"""
import glob
import os
import shutil
from pathlib import Path

from ._library import check_library_file, model_library, read_manifest, shared_library
from .build import cache_root
from .errors import LibraryMismatchError, ModelCacheError
from .filelock import LockFile

__all__ = ["BUILD_WAIT", "problem", "build", "cached_library"]

#: most seconds a process waits for another one's build of the same model (generation and
#: compilation of a spatial model take about a minute)
BUILD_WAIT = 1800.0


def problem(folder, digest=None):
    """Why ``folder`` is not a complete model folder (a sentence), or None when it is."""
    folder = Path(folder)
    if not folder.is_dir():
        return "not built yet"
    try:
        manifest = read_manifest(folder / "manifest.json")
        if digest is not None and manifest["source_hash"] != digest:
            return f"{folder / 'manifest.json'}: generated from other sources (hash {manifest['source_hash'][:12]})"
        if "library_sha256" not in manifest:
            return f"{folder / 'manifest.json'}: records no compiled library (size and SHA-256)"
        check_library_file(manifest, shared_library(folder, manifest["library"]))
    except LibraryMismatchError as exc:
        return str(exc)
    return None


def _parent(folder):
    """The folder's parent, created if missing; ModelCacheError naming it when that fails."""
    parent = folder.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        if not os.access(parent, os.W_OK | os.X_OK):
            raise PermissionError("not writable")
    except OSError as exc:
        raise ModelCacheError(f"model folder {folder}: cannot write into {parent} ({exc.strerror or exc}); "
                              f"set $PYCOOP_CACHE (or --out) to a writable folder") from None
    return parent


def _lock(folder, say):
    lock = LockFile(_parent(folder) / f".{folder.name}.lock")
    try:
        return lock.acquire(BUILD_WAIT, on_wait=lambda pid: say and say(
            f"waiting for process {pid}, which is building {folder}"))
    except TimeoutError as exc:
        raise ModelCacheError(f"model folder {folder}: {exc}; stop that process or try again later") from None
    except OSError as exc:
        raise ModelCacheError(f"model folder {folder}: cannot lock {lock.path} ({exc.strerror or exc})") from None


def _remove(path):
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        try:
            path.unlink()
        except FileNotFoundError:
            pass


def _check_replaceable(folder):
    """Refuse to replace something that is not a model folder (a user's ``--out`` of other files;
    in the cache's own folder anything is replaced)."""
    if folder.is_symlink() or (folder.exists() and not folder.is_dir()):
        raise ModelCacheError(f"model folder {folder}: exists and is not a folder; give another path")
    if folder.parent.resolve() == (cache_root() / "models").resolve():
        return
    if folder.is_dir() and any(folder.iterdir()) and not (folder / "manifest.json").exists():
        raise ModelCacheError(f"model folder {folder}: a folder of other files (no manifest.json); a model "
                              f"folder is replaced whole, give a new or empty folder")


def build(folder, write, say=None):
    """(Re)build ``folder``: ``write(tmp)`` writes and compiles the model into the empty folder
    ``tmp``, which then replaces ``folder`` (module docstring). Returns ``folder``."""
    folder = Path(folder).absolute()
    with _lock(folder, say):
        _build_locked(folder, write)
    return folder


def _build_locked(folder, write):
    _check_replaceable(folder)
    parent = folder.parent
    for kind in ("tmp", "old"):   # left by killed builds (the lock is this process's now)
        for leftover in parent.glob(f".{glob.escape(folder.name)}.{kind}-*"):
            _remove(leftover)
    tmp = parent / f".{folder.name}.tmp-{os.getpid()}"
    try:
        tmp.mkdir()
        write(tmp)
        if folder.exists():
            old = parent / f".{folder.name}.old-{os.getpid()}"
            os.rename(folder, old)
            os.rename(tmp, folder)
            _remove(old)
        else:
            os.rename(tmp, folder)
    except OSError as exc:
        raise ModelCacheError(f"model folder {folder}: cannot write it ({exc.strerror or exc}: "
                              f"{exc.filename or tmp})") from None
    finally:
        _remove(tmp)


def cached_library(folder, digest, write, say=None):
    """The ModelLibrary of ``folder``, built first (``build(folder, write)``) when it is not
    complete for the content hash ``digest`` or does not load; ``say(text)`` reports a build
    or a wait. A fresh build that does not load raises its LibraryMismatchError."""
    folder = Path(folder).absolute()
    if problem(folder, digest) is None:
        library, _ = _load(folder)
        if library is not None:
            return library
    with _lock(folder, say):
        reason = problem(folder, digest)   # None when another process built it while this one waited
        if reason is None:
            library, reason = _load(folder)
            if library is not None:
                return library
        if say:
            say(f"building {folder} ({reason})")
        _build_locked(folder, write)
    return model_library(folder)


def _load(folder):
    """(ModelLibrary, None), or (None, why it does not load)."""
    try:
        return model_library(folder), None
    except LibraryMismatchError as exc:
        return None, str(exc)
