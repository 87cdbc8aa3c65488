"""Write ``generated/`` from the symbolic functions: C source, header and manifest.

Deterministic: the same symbolic sources and CasADi version give byte-identical files.
"""
import json
import re
import tempfile
from pathlib import Path

import casadi as ca

from . import kernels, layout

from .hashing import CASADI_VERSION, source_hash  # noqa: F401 (part of codegen's interface)


def _signature(function):
    def port(names, sizes):
        return [{"name": nm, "shape": list(sz)} for nm, sz in zip(names, sizes)]
    return {
        "name": function.name(),
        "inputs": port(function.name_in(), [function.size_in(i) for i in range(function.n_in())]),
        "outputs": port(function.name_out(), [function.size_out(i) for i in range(function.n_out())]),
        "instructions": int(function.n_instructions()),
    }


_UNUSED = [
    # CasADi's entry points take arguments some functions never read; marking them
    # keeps -Wall -Wextra -Werror true without touching the compiler flags.
    (re.compile(r"(static int casadi_f\d+\(const casadi_real\*\* arg, casadi_real\*\* res, "
                r"casadi_int\* iw, casadi_real\* w, int mem\) \{\n)"),
     r"\1  (void)arg; (void)res; (void)iw; (void)w; (void)mem;\n"),
    (re.compile(r"(void \w+_release\(int mem\) \{\n)"), r"\1  (void)mem;\n"),
]


def _mark_unused(text):
    for pattern, replacement in _UNUSED:
        text = pattern.sub(replacement, text)
    return text


# CasADi's ABI lets a caller pass NULL for an input (read as zeros), and its generated bodies test
# the pointer at every element they read: two instructions each, and branches that keep gcc from
# merging the sin and cos of one angle into one sincos. For a function whose body reads its inputs
# only element by element, the exported entry point decides once (a NULL input points to zeros)
# and the body reads plainly: about 3 % fewer instructions a planar closed-loop tick. The ABI is
# unchanged; a body of any other form is left as CasADi wrote it. (Hoisting the outputs' NULL
# tests the same way, to a scratch sink, measured slower: the body's stores then go through a
# pointer array gcc reloads.)
_BODY = re.compile(r"static int (casadi_f\d+)\(const casadi_real\*\* arg, casadi_real\*\* res, casadi_int\* iw, "
                   r"casadi_real\* w, int mem\) \{\n(.*?)\n\}\n", re.S)
_ENTRY = re.compile(r"(CASADI_SYMBOL_EXPORT int (\w+)\(const casadi_real\*\* arg, casadi_real\*\* res, "
                    r"casadi_int\* iw, casadi_real\* w, int mem\)\{\n)"
                    r"  return (casadi_f\d+)\(arg, res, iw, w, mem\);\n\}")
_READ = re.compile(r"arg\[(\d+)\]\? arg\[\1\]\[(\d+)\] : 0")
_ZEROS = "casadi_zeros_in"


def _reads_element_wise(body):
    """True if the body uses arg only in CasADi's element-wise, null-tested reads."""
    return not re.search(r"\barg\b", _READ.sub("", body).replace("(void)arg;", ""))


def _hoist_null_checks(text, functions):
    """The generated C with the input NULL tests of every element-wise function at its entry point."""
    by_name = {f.name(): f for f in functions}
    entries = {m.group(3): by_name[m.group(2)] for m in _ENTRY.finditer(text) if m.group(2) in by_name}
    hoisted = {name for name, body in _BODY.findall(text)
               if name in entries and entries[name].n_in() > 0 and _reads_element_wise(body)}
    if not hoisted:
        return text

    def body(m):
        if m.group(1) not in hoisted:
            return m.group(0)
        return m.group(0).replace(m.group(2), _READ.sub(r"arg[\1][\2]", m.group(2)))

    def entry(m):
        if m.group(3) not in hoisted or entries[m.group(3)] is not by_name.get(m.group(2)):
            return m.group(0)
        n_in = entries[m.group(3)].n_in()
        return (f"{m.group(1)}  const casadi_real *in[{n_in}];\n  int i;\n"
                f"  for (i = 0; i < {n_in}; ++i) in[i] = arg[i] ? arg[i] : {_ZEROS};\n"
                f"  return {m.group(3)}(in, res, iw, w, mem);\n}}")

    zeros = max(entries[name].nnz_in(i) for name in hoisted for i in range(entries[name].n_in()))
    text = _ENTRY.sub(entry, _BODY.sub(body, text))
    first = _BODY.search(text).start()
    declaration = (f"/* pycoop generate: what a NULL input reads */\n"
                   f"static const casadi_real {_ZEROS}[{max(zeros, 1)}] = {{0}};\n\n")
    return text[:first] + declaration + text[first:]


def _model_header():
    """The text of pycoop_model.h, the one description of the kernel contract: beside this
    package in a checkout (cbuild/include) or in the installed package (pycoop/include)."""
    here = Path(__file__).resolve().parent
    for path in (here.parent / "cbuild" / "include" / "pycoop_model.h", here.parent / "include" / "pycoop_model.h"):
        if path.exists():
            return path.read_text()
    raise RuntimeError(f"pycoop_model.h not found beside {here} (cbuild/include or include)")


def _macro(text, name):
    """The body of ``#define name(X) ...`` (continuation lines joined, comments dropped)."""
    match = re.search(rf"^#define {name}\(X\)((?:[^\n]*\\\n)*[^\n]*)", text, re.M)
    if match is None:
        raise RuntimeError(f"pycoop_model.h: no #define {name}(X)")
    return re.sub(r"/\*.*?\*/", "", match.group(1).replace("\\\n", " "), flags=re.S)


def _appended(text, name, upper):
    """{slot: output} of the header's list ``name`` (PYCOOP_SOLUTION_OUTPUTS, PYCOOP_CARRIED_OUTPUTS)."""
    return {upper[slot]: out for slot, out in re.findall(r"X\((\w+), (\w+)\)", _macro(text, name))}


def _contract():
    """The header's kernel contract: the slot names in order, {slot: inputs}, {slot: (output
    names)}, and {slot: output} appended by a closed-form model and by a model solved by Newton."""
    text = _model_header()
    rows = re.findall(r"X\((\w+), (\w+), (\d+)\)", _macro(text, "PYCOOP_KERNEL_SLOTS"))
    outputs = {name: tuple(re.findall(rf"X\({slot}, (\w+)\)", _macro(text, f"PYCOOP_{slot}_OUTPUTS")))
               for slot, name, _ in rows}
    upper = {slot: name for slot, name, _ in rows}
    return (tuple(name for _, name, _ in rows), {name: int(n) for _, name, n in rows}, outputs,
            _appended(text, "PYCOOP_SOLUTION_OUTPUTS", upper), _appended(text, "PYCOOP_CARRIED_OUTPUTS", upper))


#: Kernel slots of pycoop_model.kernels, in order (read from cbuild/include/pycoop_model.h); a model
#: may leave a slot empty (the planar model has no path kernel: its runtime traces the ellipse, and
#: no frames kernel: only spatial models are drawn in 3-D).
SLOTS, SLOT_INPUTS, SLOT_OUTPUTS, SOLUTION_OUTPUTS, CARRIED_OUTPUTS = _contract()


def check_contract(functions, prefix, closed_form):
    """Raise RuntimeError unless every function has its slot's inputs and begins with its named
    outputs (pycoop_model.h), followed by what the model's kinematics append: a closed-form
    model's solution, or what a model solved by Newton carries."""
    by_slot = {f.name()[len(prefix):]: f for f in functions}
    for name, f in by_slot.items():
        if name not in SLOTS:
            raise RuntimeError(f"{f.name()}: {name!r} is not a kernel slot (pycoop_model.h: {', '.join(SLOTS)})")
        extra = (SOLUTION_OUTPUTS if closed_form else CARRIED_OUTPUTS).get(name)
        want = SLOT_OUTPUTS[name] + ((extra,) if extra else ())
        got = tuple(f.name_out())[:len(want)]
        inputs = SLOT_INPUTS[name] + (by_slot["path"].n_out() if "path" in by_slot else 3) * (name == "desired")
        if got != want or f.n_in() != inputs:
            raise RuntimeError(f"{f.name()}: {f.n_in()} inputs and outputs {list(f.name_out())}; the kernel "
                               f"contract (pycoop_model.h) asks for {inputs} inputs and outputs beginning "
                               f"{list(want)}")


def _c_strings(names):
    return ",\n".join(f'    "{n}"' for n in names)


def _c_ints(values):
    return ", ".join(str(int(v)) for v in values)


#: The dimensions a model's table and manifest carry (``kernels.dimensions()``,
#: ``spatial_kernels.dimensions(description)``; docs/model-layout.md).
DIMENSION_KEYS = ("n_coordinates", "n_carried", "n_joints", "n_arms", "arm_joints", "coordinate_joint",
                  "n_force", "n_task")


def _fixed_kin(dims):
    """(declaration, table entry) of the kin values folded into the kernels (NaN: an input), or
    no declaration and a null pointer when nothing is folded (the planar model)."""
    fixed = dims.get("kin_fixed")
    if fixed is None:
        return "", "0"
    values = ",\n".join(f"    {v!r}" if v is not None else "    NAN" for v in fixed)
    return f"static const double KIN_FIXED[] = {{\n{values}\n}};\n", "KIN_FIXED"


def _table(name, prefix, digest, functions, dims):
    """The model library's table (pycoop_model.h): dims, names, kernel entry points, folded kin."""
    by_name = {f.name()[len(prefix):]: f for f in functions}
    slots = []
    for kernel in SLOTS:
        f = by_name.get(kernel)
        if f is None:
            slots.append("    {0, 0, 0, 0, 0, 0, 0, 0}")
            continue
        sym = f.name()
        slots.append(f"    {{\"{sym}\", {sym}, {f.n_in()}, {f.n_out()}, "
                     f"{sym}_SZ_ARG, {sym}_SZ_RES, {sym}_SZ_IW, {sym}_SZ_W}}")
    fixed_declaration, fixed_entry = _fixed_kin(dims)
    return (
        "/* Written by pycoop generate; do not edit. The model table of pycoop_model.h. */\n"
        + ("#include <math.h>\n" if fixed_declaration else "") +
        "#include \"pycoop_model.h\"\n"
        f"#include \"{prefix}kernels.h\"\n\n"
        f"static const char *const KIN_NAMES[] = {{\n{_c_strings(dims['kin_names'])}\n}};\n"
        f"static const char *const THETA_NAMES[] = {{\n{_c_strings(dims['theta_names'])}\n}};\n"
        f"static const int ARM_JOINTS[] = {{{_c_ints(dims['arm_joints'])}}};\n"
        f"static const int COORDINATE_JOINT[] = {{{_c_ints(dims['coordinate_joint'])}}};\n"
        + fixed_declaration + "\n"
        "static const pycoop_model MODEL = {\n"
        f"    PYCOOP_MODEL_ABI_VERSION, \"{name}\", \"{prefix}\",\n"
        f"    \"{digest}\",\n"
        f"    \"{CASADI_VERSION}\",\n"
        f"    {dims['n_coordinates']}, {dims['n_carried']}, {dims['n_joints']}, {dims['n_arms']}, ARM_JOINTS, "
        f"COORDINATE_JOINT, {dims['n_force']}, {dims['n_task']},\n"
        f"    {dims['n_pose']}, {len(dims['kin_names'])}, "
        f"{len(dims['theta_names'])}, {dims['n_health']}, {dims['n_desired_health']}, "
        f"{dims['singular_tolerance']!r}, {dims['closure_iterative']}, {dims['revolute_mask']}, {dims['n_path']},\n"
        "    KIN_NAMES, THETA_NAMES,\n"
        "    {\n" + ",\n".join("    " + s for s in slots) + "\n    },\n"
        f"    {fixed_entry}\n"
        "};\n\n"
        f"PYCOOP_EXPORT const pycoop_model *{prefix}model(void) {{ return &MODEL; }}\n")


def _dims_header(prefix, dims):
    macro = prefix.upper()
    guard = macro + "DIMS_H"
    lines = [f"/* Written by pycoop generate; do not edit. Dimensions of the model {prefix}. */",
             f"#ifndef {guard}", f"#define {guard}", "",
             f"#define {macro}N_COORDINATES {dims['n_coordinates']} /* independent coordinates */",
             f"#define {macro}N_CARRIED {dims['n_carried']} /* carried coordinates */",
             f"#define {macro}N_JOINTS {dims['n_joints']} /* joints of all arms */",
             f"#define {macro}N_ARMS {dims['n_arms']} /* arms */",
             f"#define {macro}N_FORCE {dims['n_force']} /* internal-wrench channels */",
             f"#define {macro}N_TASK {dims['n_task']} /* object motion / wrench dimension */",
             f"#define {macro}N_POSE {dims['n_pose']} /* object pose coordinates */",
             f"#define {macro}N_KIN {len(dims['kin_names'])} /* kinematic parameters */",
             f"#define {macro}N_THETA {len(dims['theta_names'])} /* inertial parameters */",
             "", f"#endif /* {guard} */", ""]
    return "\n".join(lines)


def spatial_dims(description):
    """Dimensions and parameter names of a spatial model (symbolic/spatial_kernels.py)."""
    from . import spatial_kernels
    from .spatial_chain import kin_fixed
    from .spatial_path import PATH_NAMES
    sizes = spatial_kernels.dimensions(description)
    joints = [joint for arm in description["arms"] for joint in arm["joints"]]   # arm order
    mask = sum(1 << j for j, joint in enumerate(joints) if joint["type"] == "revolute")
    return {**sizes, "n_pose": 12, "kin_names": list(spatial_kernels.kin_names(description)),
            "theta_names": list(spatial_kernels.theta_names(description)), "n_health": sizes["n_arms"],
            "n_desired_health": 1, "singular_tolerance": SPATIAL_SINGULAR_TOLERANCE, "closure_iterative": 1,
            "revolute_mask": mask, "n_path": len(PATH_NAMES), "kin_fixed": kin_fixed(description)}


#: |det J_i| (m³ for six revolute joints) below this is singular in a spatial model
SPATIAL_SINGULAR_TOLERANCE = 1e-5


def planar_dims():
    """Dimensions and parameter names of the built-in planar model."""
    return {**kernels.dimensions(), "n_pose": layout.N_POSE,
            "kin_names": list(layout.KIN_NAMES), "theta_names": list(layout.THETA_NAMES),
            "n_health": 3, "n_desired_health": 2, "singular_tolerance": layout.SINGULAR_TOLERANCE,
            "closure_iterative": 0, "revolute_mask": 0b111111, "n_path": 0}


def render(name=kernels.NAME, prefix=kernels.PREFIX, functions=None, dims=None, description=None):
    """Return {file name: text} of a model's folder (the built-in planar model by default):
    ``<prefix>kernels.c/.h`` (CasADi), ``<prefix>model.c`` (the table), ``<prefix>dims.h``
    and ``manifest.json``."""
    if ca.__version__ != CASADI_VERSION:
        raise RuntimeError(f"casadi=={CASADI_VERSION} is pinned (its version is written into every "
                           f"generated file); this environment has {ca.__version__}")
    spatial = description is not None and description.get("kind") == "spatial"
    if functions is None:
        if spatial:
            from . import spatial_kernels
            functions = spatial_kernels.build(description, prefix)
        else:
            functions = kernels.build(prefix)
    if dims is None:
        dims = spatial_dims(description) if spatial else planar_dims()
    check_contract(functions, prefix, closed_form=not dims["closure_iterative"])
    base = prefix + "kernels"
    gen = ca.CodeGenerator(base + ".c", {"with_header": True, "casadi_int": "int",
                                         "verbose": False, "mex": False})
    for function in functions:
        gen.add(function)
    files = {}
    # CasADi writes the files itself; render into a scratch directory and read them back.
    with tempfile.TemporaryDirectory() as tmp:
        gen.generate(tmp + "/")
        for fname in (base + ".c", base + ".h"):
            files[fname] = Path(tmp, fname).read_text()
    files[base + ".c"] = _hoist_null_checks(_mark_unused(files[base + ".c"]), functions)
    digest = source_hash(description)
    manifest = {
        "generator": "pycoop generate",
        "casadi_version": CASADI_VERSION,
        "source_hash": digest,
        "name": name,
        "prefix": prefix,
        "library": "lib" + prefix.rstrip("_"),
        **{key: dims[key] for key in DIMENSION_KEYS},
        "n_pose": dims["n_pose"],
        "n_health": dims["n_health"],
        "n_desired_health": dims["n_desired_health"],
        "singular_tolerance": dims["singular_tolerance"],
        "closure_iterative": dims["closure_iterative"],
        "revolute_mask": dims["revolute_mask"],
        "n_path": dims["n_path"],
        "kin_names": list(dims["kin_names"]),
        "theta_names": list(dims["theta_names"]),
        "kin_fixed": dims.get("kin_fixed"),
        "kernels": [f.name()[len(prefix):] for f in functions],
        "functions": [_signature(f) for f in functions],
    }
    if description is not None:
        manifest["description"] = description
    files["manifest.json"] = json.dumps(manifest, indent=2) + "\n"
    files[prefix + "model.c"] = _table(name, prefix, digest, functions, dims)
    files[prefix + "dims.h"] = _dims_header(prefix, dims)
    return files


def write(out_dir, **model):
    """Write the rendered files of a model (``render``'s arguments) into ``out_dir``; return their names."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    files = render(**model)
    for name, text in files.items():
        (out_dir / name).write_text(text)
    return sorted(files)


def check(out_dir, **model):
    """Names of files in ``out_dir`` that differ from what ``render`` gives (empty: current)."""
    out_dir = Path(out_dir)
    stale = []
    for name, text in render(**model).items():
        path = out_dir / name
        if not path.exists() or path.read_text() != text:
            stale.append(name)
    return stale
