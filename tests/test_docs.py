"""docs/: every model tag that netheat cites resolves in docs/model.md, and docs/README.md names files that exist.

The code cites the model document in these forms (see netheat/conductance.py, netheat/microstructure/,
netheat/materials.py):

* equations ``(M4)``, ranges ``(M1)-(M23)`` and ``(M11-M14)``, ``(M6)/(M7)``, ``(M28 note)``, ``model.md M27``;
* paper equations ``[2-5]``, ranges ``[2-6]-[2-9]``, ``[4-1]``;
* structural-index equations ``(S3)``, ranges ``(S1)-(S4)`` and ``S1-S4``;
* notes ``model.md U4``, ``(U12)``, ``(U12; ...``, ``(..., U10)``, ``U11 of model.md``;
* sections ``model.md section 11``, ``model.md sections 9, 10``.

A tag counts as defined if it appears in docs/model.md (there every equation line carries its tag and every
note opens its bullet of section 12). A bare ``U<n>`` elsewhere (e.g. numpy's ``"U64"`` dtype) is not a citation.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
MODEL = DOCS / "model.md"

_M_RANGE = re.compile(r"(?<!\w)\(?M(\d+)\)?\s*[-–]\s*\(?M(\d+)\b")
_M_ONE = re.compile(r"(?:\(|model\.md\s+|[-–/]\(?)M(\d+)\b")
_PAPER_RANGE = re.compile(r"\[([24])-(\d+)\]\s*[-–]\s*\[\1-(\d+)\]")
_PAPER_ONE = re.compile(r"\[([24])-(\d+)\]")
_S_RANGE = re.compile(r"(?<![\w.])\(?S(\d+)\)?\s*[-–]\s*\(?S(\d+)\b")
_S_ONE = re.compile(r"\(S(\d+)\)")
_U_ONE = re.compile(r"(?:model\.md\s+|\(|,\s)U(\d+)(?=\)|;|,|:|\s+of\s+model\.md)")
_SECTION = re.compile(r"model\.md[,)]?\s+\(?sections?\s+(\d+(?:\s*,\s*\d+)*)")


def _span(a: str, b: str) -> list[int]:
    a, b = int(a), int(b)
    return list(range(a, b + 1)) if a <= b else [a, b]


def cited_tags(text: str) -> dict[str, set[str]]:
    """Tags cited in ``text``, by kind, written the way docs/model.md writes them."""
    m, paper, s, u, sec = set(), set(), set(), set(), set()
    for a, b in _M_RANGE.findall(text):
        m.update(f"(M{n})" for n in _span(a, b))
    m.update(f"(M{n})" for n in _M_ONE.findall(text))
    for kind, a, b in _PAPER_RANGE.findall(text):
        paper.update(f"[{kind}-{n}]" for n in _span(a, b))
    paper.update(f"[{kind}-{n}]" for kind, n in _PAPER_ONE.findall(text))
    for a, b in _S_RANGE.findall(text):
        s.update(f"(S{n})" for n in _span(a, b))
    s.update(f"(S{n})" for n in _S_ONE.findall(text))
    u.update(f"U{n}" for n in _U_ONE.findall(text))
    for group in _SECTION.findall(text):
        sec.update(f"## {n}." for n in re.split(r"\s*,\s*", group))
    return {"M": m, "paper": paper, "S": s, "U": u, "section": sec}


def _sources() -> list[Path]:
    files = sorted(p for p in (ROOT / "netheat").rglob("*.py") if "__pycache__" not in p.parts)
    return files + [ROOT / "README.md"]


def _citations(kind: str) -> dict[str, list[str]]:
    """tag -> the files (relative to the repository) that cite it."""
    out: dict[str, list[str]] = {}
    for path in _sources():
        for tag in cited_tags(path.read_text(encoding="utf-8"))[kind]:
            out.setdefault(tag, []).append(str(path.relative_to(ROOT)))
    return out


def _is_defined(kind: str, tag: str, doc: str) -> bool:
    if kind == "U":
        return re.search(rf"\b{tag}\b", doc) is not None
    if kind == "section":
        return re.search(rf"^{re.escape(tag)}\s", doc, re.M) is not None
    return tag in doc


def _natural(tag: str):
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", tag)]


@pytest.fixture(scope="module")
def model_doc() -> str:
    assert MODEL.is_file(), f"{MODEL.relative_to(ROOT)} is missing"
    return MODEL.read_text(encoding="utf-8")


@pytest.mark.parametrize("kind", ["M", "U", "paper", "S", "section"])
def test_every_cited_tag_is_defined_in_model_md(kind, model_doc):
    cited = _citations(kind)
    if kind in ("M", "U"):
        assert cited, f"no {kind} citations found: the collector no longer matches how netheat cites model.md"
    missing = sorted((t for t in cited if not _is_defined(kind, t, model_doc)), key=_natural)
    assert not missing, (f"{len(missing)} {kind} tag(s) cited but not defined in docs/model.md:\n"
                         + "\n".join(f"  {t}  (cited in {', '.join(cited[t])})" for t in missing))


def test_collector_reads_the_citation_forms_and_skips_other_words():
    text = ('"""(M9) [2-4] ... (M11)-(M14) [2-6]-[2-9], (M15-M19), (M6)/(M7), (M28 note), model.md M27,\n'
            'model.md U4). (r := r_ij, U10) (U11 of model.md (U12; model.md section 11, model.md sections 9, 10\n'
            'model.md (S1)-(S4), S1-S4 """\n'
            'dtype = {"str": "U64"}; st.S6 - S6_ref; NUMBER M3 OF; U2 alone\n')
    got = cited_tags(text)
    assert got["M"] == {f"(M{n})" for n in (6, 7, 9, 11, 12, 13, 14, 15, 16, 17, 18, 19, 27, 28)}
    assert got["paper"] == {"[2-4]", "[2-6]", "[2-7]", "[2-8]", "[2-9]"}
    assert got["U"] == {"U4", "U10", "U11", "U12"}
    assert got["S"] == {"(S1)", "(S2)", "(S3)", "(S4)"}
    assert got["section"] == {"## 9.", "## 10.", "## 11."}


def test_model_md_defines_the_full_numbering(model_doc):
    for tag in [f"(M{n})" for n in range(1, 32)] + [f"(S{n})" for n in range(1, 5)]:
        assert tag in model_doc, tag
    notes = {int(n) for n in re.findall(r"^\* U(\d+)\b", model_doc, re.M)}
    assert notes == set(range(1, 14)), sorted(notes)


def test_docs_readme_names_files_that_exist():
    readme = DOCS / "README.md"
    assert readme.is_file(), "docs/README.md is missing"
    text = readme.read_text(encoding="utf-8")
    links = [t.split("#")[0] for t in re.findall(r"\]\(([^)\s]+)\)", text)]
    links = [t for t in links if t and not re.match(r"[a-z]+:", t)]
    assert links, "docs/README.md links no file"
    missing = [t for t in links if not (DOCS / t).exists()]
    named = re.findall(r"`([\w./-]+\.(?:md|py))`", text)
    missing += [t for t in named if not ((DOCS / t).exists() or (ROOT / t).exists())]
    assert not missing, "docs/README.md names files that do not exist: " + ", ".join(missing)
    unlisted = sorted(p.name for p in DOCS.glob("*.md") if p.name != "README.md" and p.name not in links)
    assert not unlisted, "docs/README.md does not link: " + ", ".join(unlisted)
