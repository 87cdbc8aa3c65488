"""The manual's generated tables: the scenario keys, the kin/Θ layouts and the kernel signatures,
from the code.

    python docs/manual_tables.py [--spatial-manifest FILE] [--write]

renders every table between the markers ``<!-- table: NAME -->`` and ``<!-- end table -->`` of
docs/scenarios.md, docs/model-layout.md and docs/kernels.md: the scenario keys from the schemas
the scenarios are validated with (``Scenario.schema`` of the built-in ``seed`` and ``dual-ur5``:
every planar key, then the spatial keys that differ), the layouts from ``pycoop.mechanisms.planar`` (the built-in
planar model) and ``pycoop.urdf.kin_names()`` / ``theta_names()`` (spatial), the kernel
signatures from ``generated/planar/manifest.json`` and a spatial model's manifest (a generated
model's folder, e.g. ``pycoop generate SCENARIO`` prints it). Without ``--write`` it prints the
names of the tables that differ from the pages and exits 1 if any does; the tests run the same
comparison (tests/test_docs.py).
"""
import json
import re
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
PAGES = ("scenarios.md", "model-layout.md", "kernels.md")
_BLOCK = re.compile(r"(<!-- table: ([a-z_]+) -->\n)(.*?)(<!-- end table -->)", re.S)

# -- meanings of the layout entries (the names themselves come from the code) ----------------

_PLANAR_KIN = {
    "gravity_x": ("acceleration of gravity, x", "m/s²"),
    "gravity_y": ("acceleration of gravity, y", "m/s²"),
    "base_x": ("x of the first joint in the world", "m"),
    "base_y": ("y of the first joint in the world", "m"),
    "base_theta": ("angle of the base (the zero of joint 1)", "rad"),
    "grasp_x": ("x of the end-effector frame in the object frame", "m"),
    "grasp_y": ("y of the end-effector frame in the object frame", "m"),
    "grasp_cos": ("cosine of the grasp angle (unit vector with grasp_sin to 1e-12)", "1"),
    "grasp_sin": ("sine of the grasp angle", "1"),
    "elbow": ("inverse-kinematics branch: the sign of sin q₂ (±1)", "1"),
    "length1": ("link 1, joint to joint", "m"),
    "length2": ("link 2, joint to joint", "m"),
    "length3": ("link 3, joint 3 to the tip", "m"),
}
_PLANAR_THETA = {
    "m": ("mass", "kg"),
    "mc": ("mass × distance of the centre of mass from the joint, along the link", "kg m"),
    "I": ("inertia about the joint, I_c + m c²", "kg m²"),
}
_FRAME = {
    "base": "base_link in the world",
    "tip": "the tip (end-effector) frame in the last moving link's frame",
    "grasp": "the tip frame in the object frame",
}
_FIELD = {"x": "origin x", "y": "origin y", "z": "origin z"}
_SPATIAL_LINK = {
    "m": ("mass", "kg"), "mcx": ("m·c_x", "kg m"), "mcy": ("m·c_y", "kg m"), "mcz": ("m·c_z", "kg m"),
    "Ixx": ("I_xx about the link frame's origin", "kg m²"), "Ixy": ("I_xy", "kg m²"),
    "Iyy": ("I_yy", "kg m²"), "Ixz": ("I_xz", "kg m²"), "Iyz": ("I_yz", "kg m²"), "Izz": ("I_zz", "kg m²"),
}
_SPATIAL_OBJECT = {
    "m": ("mass", "kg"), "mcx": ("m·c_x, c the COM in the object frame", "kg m"), "mcy": ("m·c_y", "kg m"),
    "mcz": ("m·c_z", "kg m"), "Ixx": ("I_xx about the object frame's origin, object axes", "kg m²"),
    "Ixy": ("I_xy", "kg m²"), "Iyy": ("I_yy", "kg m²"), "Ixz": ("I_xz", "kg m²"), "Iyz": ("I_yz", "kg m²"),
    "Izz": ("I_zz", "kg m²"),
}


def _arm(tag):
    return f"arm {tag}"


def _planar_kin_meaning(name):
    if "." not in name:
        return _PLANAR_KIN[name]
    tag, key = name.split(".")
    text, unit = _PLANAR_KIN[key]
    return f"{_arm(tag)}: {text}", unit


def _planar_theta_meaning(name):
    parts = name.split(".")
    if parts[0] == "object":
        return {"m": ("object: mass", "kg"), "I": ("object: inertia about its centre of mass", "kg m²")}[parts[1]]
    tag, link, key = parts
    text, unit = _PLANAR_THETA[key]
    return f"{_arm(tag)}, {link}: {text}", unit


def _spatial_kin_meaning(name):
    if name.startswith("gravity_"):
        return f"acceleration of gravity, world {name[-1]}", "m/s²"
    tag, frame, field = name.split(".")
    if frame.startswith("joint"):
        k = int(frame[5:])
        where = (f"joint {k}'s frame at zero joint value in "
                 + ("base_link's frame" if k == 1 else f"moving link {k - 1}'s frame"))
    else:
        where = _FRAME[frame]
    what = _FIELD.get(field) or f"rotation entry R[{field[1]}][{field[2]}] (row-major)"
    return f"{_arm(tag)}, {where}: {what}", "m" if field in _FIELD else "1"


def _spatial_theta_meaning(name):
    parts = name.split(".")
    if parts[0] == "object":
        text, unit = _SPATIAL_OBJECT[parts[1]]
        return f"object: {text}", unit
    tag, link, key = parts
    text, unit = _SPATIAL_LINK[key]
    return f"{_arm(tag)}, {link} (the child link of joint {link[4:]}): {text}", unit


def _layout(names, meaning):
    yield "| index | name | meaning | unit |"
    yield "|---|---|---|---|"
    for i, name in enumerate(names):
        text, unit = meaning(name)
        yield f"| {i} | `{name}` | {text} | {unit} |"


# -- scenario keys -----------------------------------------------------------------------------

#: how the schema's sections are written in a scenario file
_SECTION = {"arm": "`[[arms]]`", "link": "`[[arms.links]]`"}


def _cell(text):
    """``text`` in a Markdown table cell (its bars escaped)."""
    return text.replace("|", "\\|")


def _default(value):
    if isinstance(value, (list, tuple)):
        return str(list(value))
    if isinstance(value, (str, int, float)):
        return str(value)
    return "required"    # the schema's marker of a key without a default


def _keys(schema, keep=lambda section, key: True):
    """The rows of a key table: section, key, default, meaning (the schema's doc, with its unit)."""
    yield "| section | key | default | meaning |"
    yield "|---|---|---|---|"
    for section, specs in schema.items():
        first = True
        for key, spec in specs.items():
            if not keep(section, key):
                continue
            label = _SECTION.get(section, f"`{section}`") if first else ""
            first = False
            yield f"| {label} | `{key}` | {_cell(_default(spec['default']))} | {_cell(spec['doc'])} |"


def scenario_tables():
    """{"planar_keys", "spatial_keys"}: every key of the planar schema, and the keys of the spatial
    schema that it adds or that differ from the planar one."""
    import pycoop
    planar = pycoop.load_scenario("seed").schema
    spatial = pycoop.load_scenario("dual-ur5").schema
    comparable = lambda spec: dict(spec, default=_default(spec["default"]))
    differs = lambda section, key: (key not in planar.get(section, {})
                                    or comparable(planar[section][key]) != comparable(spatial[section][key]))
    return {"planar_keys": list(_keys(planar)), "spatial_keys": list(_keys(spatial, differs))}


# -- kernel signatures -------------------------------------------------------------------------

def _shape(port):
    rows, cols = port["shape"]
    return f"`{port['name']}` ({rows})" if cols == 1 else f"`{port['name']}` ({rows}×{cols})"


def _signatures(manifest):
    prefix = manifest["prefix"]
    yield "| slot | kernel | inputs | outputs |"
    yield "|---|---|---|---|"
    for slot, f in enumerate(manifest["functions"]):
        name = f["name"][len(prefix):]
        yield (f"| {slot} | `{name}` | {', '.join(_shape(p) for p in f['inputs'])} | "
               f"{', '.join(_shape(p) for p in f['outputs'])} |")


def planar_manifest():
    return json.loads((ROOT / "generated" / "planar" / "manifest.json").read_text())


def tables(spatial_manifest=None):
    """{table name: markdown lines} of every generated table (the spatial kernels only with a
    spatial model's manifest)."""
    from pycoop import urdf
    from pycoop._library import model_library
    from pycoop.mechanisms import planar
    out = {
        "planar_kin": list(_layout(planar.kin_names(), _planar_kin_meaning)),
        "planar_theta": list(_layout(model_library().manifest["theta_names"], _planar_theta_meaning)),
        "spatial_kin": list(_layout(urdf.kin_names(), _spatial_kin_meaning)),
        "spatial_theta": list(_layout(urdf.theta_names(), _spatial_theta_meaning)),
        "planar_kernels": list(_signatures(planar_manifest())),
        **scenario_tables(),
    }
    if spatial_manifest is not None:
        out["spatial_kernels"] = list(_signatures(spatial_manifest))
    return out


def render(text, rendered):
    """``text`` with every marked table present in ``rendered`` replaced; (new text, names of the
    tables that changed)."""
    changed = []

    def replace(m):
        name = m.group(2)
        if name not in rendered:
            return m.group(0)
        body = "\n".join(rendered[name]) + "\n"
        if body != m.group(3):
            changed.append(name)
        return m.group(1) + body + m.group(4)

    return _BLOCK.sub(replace, text), changed


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    write, manifest = "--write" in argv, None
    if "--spatial-manifest" in argv:
        at = argv.index("--spatial-manifest")
        if at + 1 >= len(argv):
            print("--spatial-manifest: expected a manifest.json path", file=sys.stderr)
            return 2
        manifest = json.loads(Path(argv[at + 1]).read_text())
    rendered, stale = tables(manifest), []
    for page in PAGES:
        path = DOCS / page
        text, changed = render(path.read_text(encoding="utf-8"), rendered)
        stale += [f"{page}: {name}" for name in changed]
        if write and changed:
            path.write_text(text, encoding="utf-8")
    for line in stale:
        print(("rewrote " if write else "stale: ") + line)
    return 1 if stale and not write else 0


if __name__ == "__main__":
    raise SystemExit(main())
