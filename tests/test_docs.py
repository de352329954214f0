"""Every citation of the project's documentation resolves: the cited ``docs/`` file exists and
holds the cited section or label as a heading or label.

A citation is a document name, with or without ``.md`` and a path (``conventions.md``,
``docs/conventions.md``, ``formats/wamit.md``, ``fluid-memory``), followed by labels:

* ``§8.3``, ``§3.1–3.2`` (both ends), ``§1, §4`` (a list), ``section 5``, a bare ``5.1`` after a
  ``.md`` name or a hyphenated name (``fluid-memory 3.4 step 6``);
* ``P9``, ``P1 and P6`` (fluid-memory's properties, wamit's pitfalls), ``D2`` (veres's MSS
  deviations).

A bare ``§4.7`` (no document named before it) refers to the file's home document: the first
document the file cites, or in a document of ``docs/`` the document itself. Sections of other
publications (``DNV-RP-C205 §2.3.5``) are listed in :data:`EXTERNAL`. A document named without a
label only has to exist; a citation of the specifications outside the repository
(``../shared/docs/...``) is a defect.

Scanned: the package (code, messages, templates), the tests, the benchmarks, README.md, the
Makefile and the documentation itself (its cross-references).

In a document, a section or label is found as a heading (``### 8.3 Phase reference``,
``## P9 — ...``), the first cell of a table row (``| P9 | ...``) or a bold list item
(``- **P2** ...``).
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"

SCANNED = ["hydro2vessel", "tests", "benchmarks", "docs", "README.md", "Makefile", "pyproject.toml"]
SUFFIXES = {".py", ".md", ".toml", ".html", ".csv", ".txt", ""}
# sections of other publications, not of ours (the text right before the section sign)
EXTERNAL = ("DNV-RP-C205", "Marine Hydrodynamics", "Handbook")

NUMBER = r"\d+(?:\.\d+)*"
RANGE = rf"{NUMBER}(?:\s*[–-]\s*§?\s*{NUMBER})?"
SECTION = rf"(?:§\s*|sections?\s+){RANGE}"
LETTERED = r"[PD]\d+"
JOIN = r"(?:\s*,\s*|\s+and\s+|\s*/\s*)"
# a document name: a path ending in .md, or one of the project's document names without .md
PATH = r"(?:[\w.-]+/)*[\w-]+\.md"


# the documents' names, also those of documents that may be missing (their citations must fail,
# not be read as sections of another document); "mss-export" is the specs' name of formats/mss.md
NAMES = ("conventions", "fluid-memory", "simulation", "exports", "checks", "cli", "batch", "control-models",
         "wamit", "veres", "seaway", "capytaine", "nemoh", "aqwa", "hams", "mss", "mss-export")


@functools.lru_cache(maxsize=1)
def _names() -> tuple[str, ...]:
    """Document names that may be cited without ``.md`` (only with a label after them)."""
    return tuple(sorted({p.stem for p in DOCS.rglob("*.md") if p.stem not in ("README", "index")} | set(NAMES),
                        key=len, reverse=True))


@dataclass(frozen=True)
class Citation:
    file: str        # where it was found, relative to ROOT
    line: int
    document: str    # as written
    labels: tuple    # section numbers ("8.3") and labels ("P9"); () for the document alone
    text: str

    def __str__(self) -> str:
        return f"{self.file}:{self.line}: {self.text!r}"


def _labels(text: str) -> tuple:
    """('8.3', '3.1', '3.2', 'P9', ...) of a label run such as '§3.1–3.2, §4' or 'P1 and P6'."""
    out = []
    for token in re.findall(rf"{LETTERED}|{RANGE}", text):
        if re.fullmatch(LETTERED, token):
            out.append(token)
        else:
            out += [part.strip(" §") for part in re.split(r"[–-]", token)]
    return tuple(out)


@functools.lru_cache(maxsize=1)
def _patterns():
    names = "|".join(re.escape(n) for n in _names())
    closing = r"[`'\"*)\]]*"
    label_run = rf"(?:{SECTION}|{LETTERED})(?:{JOIN}(?:{SECTION}|{LETTERED}|{NUMBER}))*"
    with_md = re.compile(rf"(?<![\w/.-])(?P<doc>{PATH}){closing}(?P<rest>(?:\s+(?:{label_run}|{NUMBER}(?!\.?\d)))?)")
    # a name without .md counts only with a label: a section sign, a lettered label, or (for a
    # hyphenated name) a bare number
    no_md = re.compile(rf"(?<![\w/.-])(?P<doc>{names})(?![\w.-]){closing}\s+(?P<rest>{label_run})")
    hyphenated = "|".join(re.escape(n) for n in _names() if "-" in n)
    numbered = re.compile(rf"(?<![\w/.-])(?P<doc>{hyphenated})(?![\w.-]){closing}\s+(?P<rest>{NUMBER}(?![\w.]))")
    bare = re.compile(rf"(?<![\w.])§\s*(?P<rest>{RANGE}(?:{JOIN}§?\s*{RANGE})*)")
    return with_md, no_md, numbered, bare


def _resolve(document: str, citing: Path | None) -> Path | None:
    """The docs file a citation names (it may not exist)."""
    path = document.replace("\\", "/")
    if not path.endswith(".md"):
        path += ".md"
    if citing is not None and citing.is_relative_to(DOCS):
        near = (citing.parent / path).resolve()      # a relative link of a document
        if near.is_relative_to(DOCS) and near.is_file():
            return near
    for prefix in ("../shared/docs/", "/shared/docs/", "shared/docs/", "docs/"):
        if path.startswith(prefix):
            path = path[len(prefix):]
    path = re.sub(r"^(?:\.\./)+", "", path)
    candidate = DOCS / path
    if "/" in path or candidate.exists():
        return candidate
    matches = list(DOCS.rglob(path))
    return matches[0] if len(matches) == 1 else candidate


def _is_ours(document: str, in_docs: bool) -> bool:
    """Documentation citations, not other Markdown files (sample_data/README.md, the README)."""
    path = document.replace("\\", "/")
    if path.endswith("README.md") and not in_docs and "formats/" not in path:
        return False
    parts = [p for p in path.split("/")[:-1] if p not in ("..", ".")]
    return all(p in ("docs", "shared", "formats", "work") for p in parts)


def citations_in(text: str, file: str = "<text>", home: str | None = None, in_docs: bool = False) -> list[Citation]:
    """Every documentation citation in ``text`` (see the module docstring); ``home`` is the
    document a bare section sign refers to (default: the first document ``text`` cites)."""
    with_md, no_md, numbered, bare = _patterns()
    found: list[tuple[int, Citation]] = []
    taken: list[tuple[int, int]] = []

    def line_of(pos):
        return text.count("\n", 0, pos) + 1

    for pattern in (with_md, no_md, numbered):
        for m in pattern.finditer(text):
            doc = m.group("doc")
            if pattern is with_md and not _is_ours(doc, in_docs):
                continue
            if text.startswith("](", m.start("doc") + len(doc)):
                continue  # the text of a Markdown link: its target follows
            start, end = m.start(), m.end()
            if any(a <= start < b for a, b in taken):
                continue
            taken.append((start, end))
            labels = _labels(m.group("rest") or "")
            found.append((start, Citation(file, line_of(start), doc, labels, text[start:end].strip())))
    found.sort(key=lambda item: item[0])
    if home is None and found:
        home = found[0][1].document
    for m in bare.finditer(text):
        start = m.start("rest") - 1
        if any(a <= start < b for a, b in taken):
            continue
        before = text[max(0, start - 40):start].rstrip("§ ")
        if any(before.endswith(ref) for ref in EXTERNAL):
            continue
        labels = _labels(m.group("rest"))
        doc = home or "<no document named in this file>"
        found.append((start, Citation(file, line_of(start), doc, labels, text[start:m.end()].strip())))
    found.sort(key=lambda item: item[0])
    return [c for _, c in found]


HEADING = r"^#{{1,6}}\s+(?:§\s*)?{label}(?:\.(?!\d)|\s|:|$)"
TABLE = r"^\|\s*(?:\*\*)?{label}(?:\*\*)?\s*\|"
ITEM = r"^\s*[-*]\s+\*\*{label}\b"


def has_label(document_text: str, label: str) -> bool:
    escaped = re.escape(label)
    return any(re.search(p.format(label=escaped), document_text, re.MULTILINE) for p in (HEADING, TABLE, ITEM))


def problems(citations, citing: Path | None = None) -> list[str]:
    """What does not resolve: a missing document, or a document without a cited label."""
    out = []
    cache: dict[Path, str] = {}
    for c in citations:
        if "shared/" in c.document.replace("\\", "/"):
            out.append(f"{c}: cites the specifications outside the repository; cite docs/ instead")
            continue
        target = _resolve(c.document, citing)
        if target is None or not target.is_file():
            out.append(f"{c}: no such document docs/{target.relative_to(DOCS) if target else c.document}")
            continue
        text = cache.setdefault(target, target.read_text(encoding="utf-8"))
        missing = [label for label in c.labels if not has_label(text, label)]
        if missing:
            out.append(f"{c}: docs/{target.relative_to(DOCS)} has no section or label {', '.join(missing)}")
    return out


def scanned_files():
    for entry in SCANNED:
        path = ROOT / entry
        files = [path] if path.is_file() else sorted(p for p in path.rglob("*") if p.is_file())
        for f in files:
            if f.suffix in SUFFIXES and "__pycache__" not in f.parts and f.name != "test_docs.py":
                yield f


def all_citations():
    out = []
    for f in scanned_files():
        text = f.read_text(encoding="utf-8", errors="replace")
        # in a document a bare section sign is one of its own sections
        in_docs = f.is_relative_to(DOCS)
        home = f.name if in_docs else None
        for c in citations_in(text, str(f.relative_to(ROOT)), home, in_docs):
            out.append((f, c))
    return out


@pytest.fixture(scope="module")
def inventory():
    return all_citations()


def test_every_cited_document_and_section_exists(inventory):
    bad = [p for f, c in inventory for p in problems([c], f)]
    assert not bad, f"{len(bad)} citation(s) do not resolve:\n" + "\n".join(bad)


def test_the_scan_finds_the_citations_it_should(inventory):
    """The scanner sees the citation forms the code uses (else the test above could pass empty)."""
    texts = {(c.file, c.document, c.labels) for _, c in inventory}
    assert len(inventory) > 150
    assert ("hydro2vessel/transforms.py", "conventions", ("8.3",)) in texts           # 'conventions §8.3'
    assert any(f == "hydro2vessel/check.py" and d == "fluid-memory" and "P9" in labels for f, d, labels in texts)
    assert any(f == "hydro2vessel/simulation/integrate.py" and labels == ("7.1",) for f, _, labels in texts)


def test_a_citation_that_does_not_resolve_fails():
    """Negative controls: a section, a label and a document that do not exist are reported, in
    every citation form; real ones are not."""
    text = "\n".join([
        "moved (conventions §8.3) and (conventions.md §99.9)",
        "approaching from below (fluid-memory P9), and P99 of fluid-memory P98",
        "``docs/no-such-document.md`` §1",
        "the layout of ``formats/wamit.md`` §6, §77",
        "(§3.1–3.77)",
        "fluid-memory 3.4 step 6; fluid-memory 3.99",
        "(``../shared/docs/conventions.md``)",
    ])
    found = citations_in(text, "fake.py")
    reported = "\n".join(problems(found))
    for wrong in ("99.9", "P98", "no-such-document", "77", "3.77", "3.99", "outside the repository"):
        assert wrong in reported, wrong
    good = citations_in("(conventions §8.3), fluid-memory P9, formats/wamit.md §6, fluid-memory 3.4", "fake.py")
    assert len(good) == 4 and problems(good) == []


def test_bare_sections_refer_to_the_file_s_home_document():
    text = "Moves (``conventions.md`` §10.1); the phase reference alone (§8.3), see DNV-RP-C205 §2.3.5."
    found = citations_in(text, "fake.py")
    assert [(c.document, c.labels) for c in found] == [("conventions.md", ("10.1",)), ("conventions.md", ("8.3",))]
    assert problems(citations_in("nothing named here (§4.7)", "fake.py"))


REQUIRED = ["index.md", "conventions.md", "fluid-memory.md", "simulation.md", "exports.md", "checks.md", "cli.md",
            "control-models.md", "batch.md"] + [f"formats/{name}.md" for name in
                                                ("README", "wamit", "veres", "seaway", "capytaine", "nemoh", "aqwa",
                                                 "hams", "mss")]


def test_the_documentation_is_complete():
    missing = [name for name in REQUIRED if not (DOCS / name).is_file()]
    assert not missing, f"docs/ lacks {missing}"
    index = (DOCS / "index.md").read_text(encoding="utf-8")
    linked = set(re.findall(r"\]\(([^)#]+\.md)", index))
    assert {name for name in REQUIRED if name != "index.md"} <= linked, "docs/index.md does not link every document"


def test_readme_links_the_documentation():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "docs/index.md" in readme
    quick_start = readme.splitlines()[:12]
    assert "## Quick start" in quick_start
    assert any(line.startswith("make demo") for line in quick_start)
    assert any(line.startswith("make test") for line in quick_start)
