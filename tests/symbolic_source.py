"""The build-time package ``symbolic/`` for tests that evaluate its CasADi expressions.

Where no installed copy is importable (plain ``pytest`` in the repository) the source tree's
package is loaded under its own name; importing this module makes ``import symbolic`` work."""
import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if importlib.util.find_spec("symbolic") is None:
    _spec = importlib.util.spec_from_file_location("symbolic", ROOT / "symbolic" / "__init__.py",
                                                   submodule_search_locations=[str(ROOT / "symbolic")])
    sys.modules["symbolic"] = importlib.util.module_from_spec(_spec)
    _spec.loader.exec_module(sys.modules["symbolic"])
