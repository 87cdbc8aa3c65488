"""The manual in docs/: its generated tables (the scenario keys, the layouts, the kernels) agree
with the code, every port of every kernel is explained, every relative link resolves, and the code
cites pages of this repository."""
import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def _tables_module():
    spec = importlib.util.spec_from_file_location("manual_tables", DOCS / "manual_tables.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _stale(rendered):
    mt = _tables_module()
    stale = []
    for page in mt.PAGES:
        stale += [f"{page}: {name}" for name in mt.render((DOCS / page).read_text(encoding="utf-8"), rendered)[1]]
    return stale


def test_layout_and_planar_kernel_tables_match_the_code():
    rendered = _tables_module().tables()
    # the sizes the runtime's model tables give (generated/planar, and the spatial kin/Θ of
    # pycoop.urdf that pycoop.mechanisms.spatial packs): one row per entry
    assert [len(rendered[k]) - 2 for k in ("planar_kin", "planar_theta", "spatial_kin", "spatial_theta")] == \
        [24, 20, 219, 130]
    assert _stale(rendered) == [], "run python docs/manual_tables.py --write"


def test_scenario_key_tables_cover_both_schemas():
    import pycoop
    rendered = _tables_module().tables()
    planar, spatial = pycoop.load_scenario("seed").schema, pycoop.load_scenario("dual-ur5").schema
    rows = lambda name: [r for r in rendered[name][2:]]
    # one row per planar key; the spatial table has the URDF keys and not the planar links'
    assert len(rows("planar_keys")) == sum(len(keys) for keys in planar.values())
    spatial_keys = {r.split("|")[2].strip() for r in rows("spatial_keys")}
    assert {"`urdf`", "`tip_link`", "`harmonics`", "`start`"} <= spatial_keys
    assert "`length`" not in spatial_keys and "`elbow`" not in spatial_keys
    assert len(rows("spatial_keys")) < sum(len(keys) for keys in spatial.values())


def test_spatial_kernel_table_matches_a_generated_model(spatial_model):
    rendered = {"spatial_kernels": _tables_module().tables(spatial_model.library.manifest)["spatial_kernels"]}
    assert _stale(rendered) == [], "run python docs/manual_tables.py --spatial-manifest MANIFEST --write"


def test_every_kernel_port_is_explained():
    text = (DOCS / "kernels.md").read_text(encoding="utf-8")
    glossary = text.split("## What each input and output means", 1)[1].split("\n## ", 1)[0]
    explained = {name for row in glossary.splitlines() if row.startswith("| `")
                 for name in re.findall(r"`(\w+)`", row.split("|")[1])}
    ports = set()
    for name in ("planar_kernels", "spatial_kernels"):
        block = text.split(f"<!-- table: {name} -->", 1)[1].split("<!-- end table -->", 1)[0]
        rows = [r for r in block.splitlines() if r.startswith("| ") and not r.startswith("| slot")]
        assert len(rows) == {"planar_kernels": 9, "spatial_kernels": 11}[name]
        for row in rows:
            cells = row.split("|")
            ports |= set(re.findall(r"`(\w+)`", cells[3] + cells[4]))
    assert ports - explained == set()


def _pages():
    return [ROOT / "README.md", ROOT / "CHANGELOG.md", *sorted(DOCS.glob("*.md"))]


@pytest.mark.parametrize("page", _pages(), ids=lambda p: p.name)
def test_relative_links_resolve(page):
    text = page.read_text(encoding="utf-8")
    missing = []
    for target in re.findall(r"\]\(([^)\s]+)\)", text):
        if re.match(r"[a-z]+:", target) or target.startswith("#"):
            continue
        path = (page.parent / target.split("#", 1)[0]).resolve()
        if not path.exists():
            missing.append(target)
    assert missing == []


def _site_copies():
    """{page: the file outside docs/ it includes for the site} (readme.md, changelog.md)."""
    copies = {}
    for page in DOCS.glob("*.md"):
        m = re.search(r"^```\{include\} (\S+)$", page.read_text(encoding="utf-8"), re.M)
        if m:
            copies[page.name] = m.group(1)
    return copies


def test_index_lists_every_page():
    index = (DOCS / "index.md").read_text(encoding="utf-8")
    copies = _site_copies()
    assert copies == {"readme.md": "../README.md", "changelog.md": "../CHANGELOG.md"}
    # a site copy is listed by the file it includes
    pages = {p.name for p in DOCS.glob("*.md")} - {"index.md"}
    assert {p for p in pages if f"({copies.get(p, p)})" not in index} == set()


def test_code_cites_the_manual_not_internal_notes():
    notes = re.compile(r"\b(SPATIAL\.md|spatial_layout\.md|kernels_contract\.md|DESIGN\.md)")
    hits = []
    for folder in ("pycoop", "symbolic", "cbuild", "tests", "docs"):
        for path in (ROOT / folder).rglob("*"):
            if path.suffix in (".py", ".c", ".h", ".toml", ".md", ".txt") and path != Path(__file__):
                hits += [f"{path.relative_to(ROOT)}:{i + 1}" for i, line in
                         enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines())
                         if notes.search(line)]
    assert hits == []


def test_speed_page_tables_are_the_kept_bench_run(tmp_path):
    # docs/speed.md's tables are docs/bench.json rendered by docs/speed_section.py, in place
    spec = importlib.util.spec_from_file_location("speed_section", DOCS / "speed_section.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    page = tmp_path / "speed.md"
    page.write_text((DOCS / "speed.md").read_text(encoding="utf-8"), encoding="utf-8")
    assert module.main([str(DOCS / "bench.json"), "--readme", str(page)]) == 0
    assert page.read_text(encoding="utf-8") == (DOCS / "speed.md").read_text(encoding="utf-8")
