"""The fenced blocks of the README and the manual's pages, and the rule that every runnable one is run.

A block is runnable if its language is ``python``, ``c``, ``sh``/``bash`` or ``console``, or if
it has no language and its first line is a ``$ `` command (a console transcript). Each runnable
block is run by tests/test_readme.py, unless the line right before it is a marker:

- ``<!-- not run: REASON -->``: the block is not run, for REASON;
- ``<!-- not run `PREFIX`: REASON -->``: the block's commands that start with PREFIX are not run.
"""
import re
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RUNNABLE = {"python": "python", "c": "c", "sh": "shell", "bash": "shell", "console": "console"}
#: a fenced block: its word (a language, or a MyST directive such as {include}), the rest of its
#: opening line, its code
_FENCE = re.compile(r"^```([\w{}-]*)[^\n]*\n(.*?)^```[ \t]*$", re.S | re.M)
_MARKER = re.compile(r"<!-- not run(?: `([^`]+)`)?:(.*?)-->\s*$")


@dataclass(frozen=True)
class Block:
    page: str           # relative to the repository root
    line: int           # of the opening fence, from 1
    language: str       # "python", "c", "shell", "console", or the fence's own word
    code: str
    before: str         # the text between the previous block and this one
    not_run: tuple = None   # (PREFIX or None, REASON) from a marker

    def __str__(self):
        return f"{self.page}:{self.line} ({self.language})"


def pages():
    """The README, the changelog and every page of docs/, relative to the repository root."""
    return ["README.md", "CHANGELOG.md", *(f"docs/{p.name}" for p in sorted((ROOT / "docs").glob("*.md")))]


def blocks(page):
    """Every fenced block of ``page``, in order."""
    text = (ROOT / page).read_text(encoding="utf-8")
    out, end = [], 0
    for m in _FENCE.finditer(text):
        word, code = m.group(1), m.group(2)
        language = RUNNABLE.get(word, word)
        if word == "" and code.startswith("$ "):
            language = "console"
        before = text[end:m.start()]
        last = before.rstrip("\n").rsplit("\n", 1)[-1]
        marker = _MARKER.match(last.strip())
        not_run = (marker.group(1), marker.group(2).strip()) if marker else None
        out.append(Block(page, text.count("\n", 0, m.start()) + 1, language, code, before, not_run))
        end = m.end()
    return out


def runnable(language, page):
    """The blocks of ``language`` in ``page`` that run (every one not marked as a whole)."""
    return [b for b in blocks(page) if b.language == language and not (b.not_run and b.not_run[0] is None)]


def commands(block):
    """A shell block's commands (continuation lines joined), without those its marker leaves out."""
    joined = re.sub(r"\\\n", " ", block.code)
    skip = block.not_run[0] if block.not_run else None
    return [c for c in joined.splitlines()
            if c.strip() and not c.lstrip().startswith("#") and not (skip and c.startswith(skip))]


def transcript(block):
    """A console block as [(command, [the output lines printed after it])]."""
    steps = []
    for line in re.sub(r"\\\n", " ", block.code).splitlines():
        if line.startswith("$ "):
            steps.append((line[2:], []))
        elif steps:
            steps[-1][1].append(line)
    return steps


def file_name(block):
    """The file a block holds, when the line before it is `` `NAME`: `` (e.g. a scenario to save)."""
    last = block.before.rstrip("\n").rsplit("\n", 1)[-1].strip()
    m = re.fullmatch(r"`([\w.-]+)`:", last)
    return m.group(1) if m else None


_NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")


def masked(text):
    """``text`` with every number written as ``#`` and runs of white space as one space."""
    return " ".join(_NUMBER.sub("#", text).split())


def missing_output(expected, actual):
    """The printed output lines not found in ``actual``, in order, numbers aside; a line with an
    elision (``...`` or ``…``) and a blank line are not compared."""
    have, at, missing = masked(actual), 0, []
    for line in expected:
        if not line.strip() or "..." in line or "…" in line:
            continue
        found = have.find(masked(line), at)
        if found < 0:
            missing.append(line)
        else:
            at = found + len(masked(line))
    return missing
