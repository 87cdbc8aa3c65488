"""The site's own Sphinx extension: navigation from index.md, the README's page, and the CLI
reference from the ``pycoop`` parsers.

- index.md lists the manual's pages as links; the site's navigation is those pages in that
  order (a hidden toctree appended when Sphinx reads index.md), so the page stays plain
  Markdown on GitHub and a page added to the list is on the site.
- A link to ``../README.md`` or ``../CHANGELOG.md`` points at the site's copy of that file
  (readme.md, changelog.md: an include of it).
- Docstrings write absolute values and norms as ``|x|``, which reStructuredText would read
  as a substitution; outside inline literals the bars are escaped before autodoc renders them.
- ``{pycoop-cli}`` renders ``pycoop --help`` and every command's ``--help``, from
  ``pycoop.cli.build_parser()`` at build time.
"""
import argparse
import os
import re

from docutils import nodes
from sphinx.util.docutils import SphinxDirective

#: the repository's files outside docs/ that the site carries, and the page that includes each
SITE_COPIES = {"../README.md": "readme.md", "../CHANGELOG.md": "changelog.md"}
_LITERAL = re.compile(r"(``.*?``)")
_LINK = re.compile(r"\]\(([a-z0-9][a-z0-9_-]*)\.md\)")
#: the width of the rendered ``--help`` text, in characters (what the theme shows unscrolled)
HELP_WIDTH = 86


def page_links(text):
    """The pages (names without ``.md``) that ``text`` links to, in order, each once."""
    seen = []
    for name in _LINK.findall(text):
        if name not in seen:
            seen.append(name)
    return seen


def _source_read(app, docname, source):
    text = source[0]
    for original, copy in SITE_COPIES.items():
        text = text.replace(f"]({original})", f"]({copy})")
    if docname == app.config.root_doc:
        pages = page_links(text)
        text += "\n\n```{toctree}\n:hidden:\n\n" + "\n".join(pages) + "\n```\n"
    source[0] = text


def escape_bars(line):
    """``line`` with every ``|`` outside a double-backquoted literal escaped for reStructuredText."""
    return "".join(part if part.startswith("``") else part.replace("|", "\\|")
                   for part in _LITERAL.split(line))


def _process_docstring(app, what, name, obj, options, lines):
    lines[:] = [escape_bars(line) for line in lines]


def command_helps():
    """[(command, its ``--help`` text)]: ``pycoop`` first, then each command in the order
    ``pycoop --help`` lists them."""
    from pycoop.cli import build_parser
    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = str(HELP_WIDTH)
    try:
        parser = build_parser()
        helps = [("pycoop", parser.format_help())]
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                helps += [(f"pycoop {name}", sub.format_help()) for name, sub in action.choices.items()]
    finally:
        if old is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = old
    return helps


class CliReference(SphinxDirective):
    """``{pycoop-cli}``: one section per command with its ``--help`` text."""

    def run(self):
        out = []
        for command, text in command_helps():
            section = nodes.section(ids=[nodes.make_id(f"cli {command}")])
            section += nodes.title(text=command)
            section += nodes.literal_block(text, text)
            out.append(section)
        return out


def setup(app):
    app.connect("source-read", _source_read)
    app.connect("autodoc-process-docstring", _process_docstring)
    app.add_directive("pycoop-cli", CliReference)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
