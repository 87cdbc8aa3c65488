"""The manual's generated tables: the kin/Θ layouts and the kernel signatures, from the code.

    python docs/manual_tables.py [--spatial-manifest FILE] [--write]

renders every table between the markers ``<!-- table: NAME -->`` and ``<!-- end table -->`` of
docs/model-layout.md and docs/kernels.md: the layouts from ``pycoop.layout`` (the built-in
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
PAGES = ("model-layout.md", "kernels.md")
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
    from pycoop import layout, urdf
    out = {
        "planar_kin": list(_layout(layout.kin_names(), _planar_kin_meaning)),
        "planar_theta": list(_layout(layout.theta_names(), _planar_theta_meaning)),
        "spatial_kin": list(_layout(urdf.kin_names(), _spatial_kin_meaning)),
        "spatial_theta": list(_layout(urdf.theta_names(), _spatial_theta_meaning)),
        "planar_kernels": list(_signatures(planar_manifest())),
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
