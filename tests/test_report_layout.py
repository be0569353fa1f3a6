"""A log's report opens on what was found (worst events, verdicts, what to do), its
inputs (profile parameters, hashes) at the end; one thousands-separator style in every
table; the cycle tables narrow enough not to scroll sideways."""

from __future__ import annotations

import re
from html.parser import HTMLParser

import pytest

from haulcli import api
from haulcli.reports.findings import findings


class _Tables(HTMLParser):
    """Every table of a page: its rows of cell texts, and the section it is in."""

    def __init__(self):
        super().__init__()
        self.tables: list[dict] = []
        self.section = ""
        self._cell: list[str] | None = None
        self._numeric = False

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "section":
            self.section = attrs.get("id") or ""
        elif tag == "table":
            self.tables.append({"section": self.section, "rows": [], "numeric": []})
        elif tag == "tr" and self.tables:
            self.tables[-1]["rows"].append([])
        elif tag in ("td", "th") and self.tables:
            self._cell = []
            self._numeric = tag == "td" and "n" in (attrs.get("class") or "").split()

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None and self.tables:
            text = " ".join("".join(self._cell).split())
            self.tables[-1]["rows"][-1].append(text)
            if self._numeric:
                self.tables[-1]["numeric"].append(text)
            self._cell = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """A log of a heavy haul (a strut bottoms out, loads over the target) and its report."""
    tmp = tmp_path_factory.mktemp("layout")
    api.sample(tmp / "T9.csv", cycles=3, seed=9, scenario="overload")
    api.analyze(tmp / "T9.csv").write(tmp / "out")
    api.report(tmp / "out", tmp / "out")
    return tmp / "out"


def test_the_report_opens_on_the_findings_and_ends_on_the_inputs(report):
    text = (report / "T9.report.html").read_text(encoding="utf-8")
    ids = re.findall(r'<section id="([a-z-]+)"', text)
    assert ids[0] == "findings" and ids[-1] == "profile", ids
    assert ids.index("events") < ids.index("cycles") < ids.index("quality") < ids.index("profile")
    findings_at = text.index('id="findings"')
    # the deepest bottoming is in the first screen, the profile's inputs and hashes last
    summary = __import__("json").loads((report / "T9.summary.json").read_text())
    deepest = summary["events"]["worst"][0]["start"]
    assert findings_at < text.index(deepest) < text.index('id="events"')
    for word in ("ideal front share", "values hash", "sha256:"):
        assert text.index(word) > text.index('id="figures"'), word
    md = (report / "T9.report.md").read_text(encoding="utf-8")
    heads = re.findall(r"^## (.+)$", md, flags=re.M)
    assert heads[0] == "What was found" and heads[-1].startswith("Inputs"), heads
    assert md.index(deepest) < md.index("## Bottoming-out events")


def test_findings_say_what_to_do():
    summary = {
        "quality": {"status": "ok", "warnings": 0, "problems": {}},
        "positions": {"LF": {}},
        "events": {
            "count": 2,
            "worst": [
                {
                    "position": "RR",
                    "start": "2024-03-04T06:03:10Z",
                    "cycle": 1,
                    "min_stroke_m": 0.0236,
                    "peak_pressure_kpa": 26965.5,
                }
            ],
        },
        "cycles": {
            "policy": {"verdict": "fail", "loads": 9, "mean_t": 360.0, "mean_percent": 104.3}
            | {"failed": ["mean_over_target"]},
            "struts": {"LR": {"state": "under-charged", "charge_ratio": 0.8, "cycles": 9}},
        },
    }
    found = findings(summary)
    assert [f.level for f in found] == ["bad", "bad", "bad"]
    assert "RR at 2024-03-04T06:03:10Z" in found[0].what and "26,966 kPa" in found[0].what
    assert "loader" in found[1].action
    assert found[2].action.startswith("LR: check its gas charge")
    quiet = {"quality": {"status": "ok", "warnings": 0}, "events": {"count": 0}}
    assert [f.level for f in findings(quiet)] == ["ok"]


_BARE = re.compile(r"(?<![\d,.:T-])-?\d{4,}(?:\.\d+)?(?![\d:Z-])")
_SEPARATED = re.compile(r"\d,\d{3}")


def _numbers_of(cells: list[str]) -> tuple[int, int]:
    bare = sum(len(_BARE.findall(c)) for c in cells)
    separated = sum(len(_SEPARATED.findall(c)) for c in cells)
    return bare, separated


def test_one_thousands_separator_style_in_every_table(report):
    page = _Tables()
    page.feed((report / "T9.report.html").read_text(encoding="utf-8"))
    assert len(page.tables) > 8
    separated_anywhere = 0
    for table in page.tables:
        bare, separated = _numbers_of(table["numeric"])
        assert bare == 0, (table["section"], table["rows"][:3])
        separated_anywhere += separated
    assert separated_anywhere > 0
    md = (report / "T9.report.md").read_text(encoding="utf-8")
    rows = [line for line in md.splitlines() if line.startswith("|") and "---" not in line]
    cells = [c.strip() for line in rows for c in line.strip("|").split("|")]
    cells = [c for c in cells if not c.startswith("`")]  # parameters as code: hashes
    assert _numbers_of(cells)[0] == 0


def test_the_cycle_tables_are_narrow_and_do_not_scroll(report):
    text = (report / "T9.report.html").read_text(encoding="utf-8")
    section = text[
        text.index('<section id="cycles">') : text.index(
            "</section>", text.index('<section id="cycles">')
        )
    ]
    assert 'class="wide"' not in section
    page = _Tables()
    page.feed(section)
    assert len(page.tables) >= 3
    assert max(len(t["rows"][0]) for t in page.tables) <= 13
