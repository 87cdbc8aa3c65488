"""The package's import graph: layers that import only downward, no cycle, imports at the top.

Every module of ``pycoop/`` is parsed with ``ast`` (imports inside functions included) and
mapped to its layer (``LAYERS``, docs/architecture.md). The test fails on an import of a
project module from a higher layer, on any cycle of imports, and on a project import inside a
function (optional third-party packages, and ``OPTIONAL_MODULES`` that need one, may be imported
where they are used). The benchmarks (``BENCHMARKS``) are imported by the command line's
``bench`` command alone.
"""
import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "pycoop"

#: low to high; a name is a module or a package (its modules, unless listed themselves)
LAYERS = (
    # 0 the native boundary: errors, input bounds and checks, the compiled library
    ("_version", "errors", "arrays", "limits", "filelock", "_abi", "_library"),
    # 1 the model cache and the generator (CasADi imported where used)
    ("build", "model_cache", "generate"),
    # 2 scenarios and the kinds of mechanism
    ("schema", "units", "urdf", "urdf_planar", "mechanisms", "scenario", "scenario_file", "scenarios", "robots"),
    # 3 the model and its packing into the C structs
    ("model", "_pack", "object_pose", "desired_path"),
    # 4 the values a scenario leaves "auto" (starts, gains) and the loop analysis they come from
    ("delay", "motion_loop", "tuning", "placement", "feasibility", "defaults", "loop_check", "identify", "log_fit",
     "excitation", "chain_fit"),
    # 5 simulation and the controller (the package's own exports sit here)
    ("controller", "diagnose", "simulation", "params_file", "mujoco_plant", "mjcf", "python_loop", "__init__"),
    # 6 sweeps of many runs
    ("sweep",),
    # 7 plots and viewers
    ("figures", "animation", "delay_plots", "identify_report", "identify_plots", "replay", "viewer", "sweep.plots",
     "work_precision_plot"),
    # 8 the command line
    ("cli",),
)
#: the benchmarks and their baselines, outside the layers: only ``cli.bench`` imports them
BENCHMARKS = ("benchmarks", "cli.bench")
#: project modules that import an optional package at their top (viser): imported where used
OPTIONAL_MODULES = ("viewer",)
#: the modules that may import a benchmark: the command line's registry and its bench command
BENCH_IMPORTERS = ("cli", "cli.bench")


def _modules():
    """{dotted name relative to pycoop ("model", "cli.args", "__init__"): path}."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE).with_suffix("").parts
        if parts[-1] == "__init__" and len(parts) > 1:
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _target(module, node, is_package):
    """The project modules an import node names (dotted, relative to pycoop), or [] for others."""
    if isinstance(node, ast.Import):
        names = [a.name for a in node.names]
        return [_known(n[len("pycoop."):] if n != "pycoop" else "__init__") for n in names
                if n == "pycoop" or n.startswith("pycoop.")]
    if node.level == 0:
        if not (node.module or "").startswith("pycoop"):
            return []
        base = node.module[len("pycoop."):] if node.module != "pycoop" else ""
    else:
        here = [] if module == "__init__" else module.split(".")
        here = here if is_package else here[:-1]
        here = here[:len(here) - (node.level - 1)]
        base = ".".join(here + ([node.module] if node.module else []))
    out = []
    for alias in node.names:
        full = f"{base}.{alias.name}" if base else alias.name
        out.append(_known(full if full in MODULES else base or "__init__"))
    return out


def _known(name):
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or "__init__"


def _imports():
    """[(importer, imported, line, at top level)] of every project import."""
    out = []
    for module, path in MODULES.items():
        tree = ast.parse(path.read_text(), str(path))
        top = {id(n) for n in tree.body}
        top |= {id(c) for n in tree.body if isinstance(n, (ast.If, ast.Try)) for c in ast.walk(n)}
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                for target in _target(module, node, path.name == "__init__.py"):
                    if target != module:
                        out.append((module, target, node.lineno, id(node) in top))
    return out


IMPORTS = _imports()


def layer_of(module):
    """(layer index, or "bench") of a module: the longest listed name that is it or holds it."""
    best, found = -1, None
    for index, names in enumerate(LAYERS):
        for name in names:
            if (module == name or module.startswith(name + ".")) and len(name) > best:
                best, found = len(name), index
    for name in BENCHMARKS:
        if (module == name or module.startswith(name + ".")) and len(name) > best:
            best, found = len(name), "bench"
    return found


def test_every_module_has_a_layer():
    assert [m for m in MODULES if layer_of(m) is None] == []


def test_no_module_imports_from_a_higher_layer():
    up = []
    for a, b, line, _ in IMPORTS:
        la, lb = layer_of(a), layer_of(b)
        if la == "bench" or la is None or lb is None:   # None: test_every_module_has_a_layer
            continue
        if lb == "bench" and a not in BENCH_IMPORTERS or lb != "bench" and lb > la:
            up.append(f"pycoop/{a} (layer {la}) imports {b} (layer {lb}) at line {line}")
    assert up == []


def _cycles(edges):
    """The strongly connected components of more than one module (Tarjan, iterative)."""
    index, low, on, stack, out, counter = {}, {}, set(), [], [], [0]
    for root in sorted(edges):
        if root in index:
            continue
        work = [(root, iter(sorted(edges.get(root, ()))))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on.add(root)
        while work:
            v, children = work[-1]
            for w in children:
                if w not in index:
                    index[w] = low[w] = counter[0]
                    counter[0] += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(edges.get(w, ())))))
                    break
                if w in on:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    component = []
                    while True:
                        w = stack.pop()
                        on.discard(w)
                        component.append(w)
                        if w == v:
                            break
                    if len(component) > 1:
                        out.append(sorted(component))
    return out


def test_the_import_graph_has_no_cycle():
    edges = {}
    for a, b, _, _ in IMPORTS:
        if layer_of(a) != "bench":
            edges.setdefault(a, set()).add(b)
    assert _cycles(edges) == []


def test_project_modules_are_imported_at_the_top():
    inside = [f"pycoop/{a}:{line} imports {b} inside a function" for a, b, line, top in IMPORTS
              if not top and layer_of(a) != "bench" and b not in OPTIONAL_MODULES]
    assert inside == []


def test_the_cycle_finder_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


@pytest.mark.parametrize("module, expected", [("model", 3), ("cli.args", 8), ("sweep.plots", 7),
                                              ("sweep.axes", 6), ("mechanisms.spatial", 2),
                                              ("benchmarks.run", "bench"), ("cli.bench", "bench")])
def test_layer_of(module, expected):
    assert layer_of(module) == expected
