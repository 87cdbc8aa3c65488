"""The manual builds as a site with no warning: ``sphinx-build -W --keep-going -b html docs OUT``,
the command docs/building-the-docs.md gives, with its API and CLI reference pages."""
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytest.importorskip("sphinx", reason="the site needs the docs extra: pip install \".[docs]\"")
pytest.importorskip("myst_parser", reason="the site needs the docs extra: pip install \".[docs]\"")
pytest.importorskip("furo", reason="the site needs the docs extra: pip install \".[docs]\"")


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("site")
    # sphinx-build's own entry point, in a process that then says whether CasADi was imported
    build = ("import sys; from sphinx.cmd.build import main; code = main(sys.argv[1:]); "
             "print('casadi' in sys.modules); sys.exit(code)")
    run = subprocess.run([sys.executable, "-c", build, "-W", "--keep-going", "-q", "-b", "html",
                          str(ROOT / "docs"), str(out)], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert run.stderr == "", run.stderr      # -q prints warnings only
    assert run.stdout.strip() == "False"     # autodoc imports pycoop, which imports no CasADi
    return out


def test_every_page_is_on_the_site(site):
    pages = {p.stem for p in (ROOT / "docs").glob("*.md")}
    assert {p for p in pages if not (site / f"{p}.html").exists()} == set()


def test_api_reference_documents_every_public_name(site):
    import pycoop
    html = (site / "api.html").read_text(encoding="utf-8")
    documented = set(re.findall(r'<dt class="sig sig-object py" id="pycoop\.(\w+)"', html))
    assert set(pycoop.__all__) - {"__version__"} - documented == set()
    # the model's functions and the delay analysis, by their module names
    assert 'id="pycoop.model.terms"' in html and 'id="pycoop.delay.delay_margin"' in html


def test_cli_reference_has_every_command_help(site):
    from pycoop.cli import build_parser
    html = (site / "cli-reference.html").read_text(encoding="utf-8")
    commands = re.search(r"\{([a-z,-]+)\}", build_parser().format_usage()).group(1).split(",")
    assert len(commands) >= 10
    for command in commands:
        assert f'id="cli-pycoop-{command}"' in html, command
    assert "--no-figures" in html and "usage: pycoop simulate" in html


def test_navigation_follows_the_index(site):
    index = (ROOT / "docs" / "index.md").read_text(encoding="utf-8")
    html = (site / "index.html").read_text(encoding="utf-8")
    listed = [p for p in re.findall(r"\]\(([a-z0-9-]+)\.md\)", index)]
    nav = re.findall(r'class="reference internal" href="([a-z0-9-]+)\.html"', html)
    assert [p for p in dict.fromkeys(nav) if p in listed] == list(dict.fromkeys(listed))
