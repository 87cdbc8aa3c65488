"""The content hash that keys generated models (no CasADi needed to compute it).

``source_hash()`` covers the symbolic sources and the pinned CasADi version (the built-in model's
manifest carries it); ``source_hash(description)`` adds a model description, canonical JSON, and
names a model generated at user time (its cache folder and its manifest).
"""
import hashlib
import json
from pathlib import Path

CASADI_VERSION = "3.8.2"
SOURCE_DIR = Path(__file__).resolve().parent


def source_hash(description=None):
    """SHA-256 (hex) over the symbolic sources (sorted by name), the CasADi version and, for a
    model generated at user time, its description."""
    digest = hashlib.sha256(CASADI_VERSION.encode())
    for path in sorted(SOURCE_DIR.glob("*.py")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    if description is not None:
        digest.update(json.dumps(description, sort_keys=True, separators=(",", ":")).encode())
    return digest.hexdigest()
