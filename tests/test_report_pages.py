"""The report explains itself: every figure has a caption naming its thesis figure, every claim a statement in
words, the deviations that explain violated claims are pages of the report, and the thesis's printed numbers
stand beside ricl's."""

import os
import re
import struct
from pathlib import Path

import pytest

from ricl.verify import printed, report, scenarios
from ricl.verify.report import deviations
from ricl.verify.report.html import STYLE


@pytest.mark.parametrize("name", sorted(scenarios.SCENARIOS))
def test_every_figure_has_a_caption(name):
    sc = scenarios.get(name)
    for fig in sc.figures():
        c = sc.caption(fig)
        assert c["title"] and c["look"].endswith("."), (fig, c)
        assert c["thesis"]


def test_thesis_figures_name_figures_the_scenarios_draw():
    for name, figs in scenarios.THESIS_FIGURES.items():
        assert name in scenarios.SCENARIOS, name
        drawn = scenarios.get(name).figures()
        assert set(figs) <= set(drawn), (name, set(figs) - set(drawn))
        for fig, thesis in figs.items():
            assert re.match(r"Figs?\. [2-5]\.\d", thesis), (name, fig, thesis)
            assert scenarios.get(name).caption(fig)["thesis"] == thesis


def test_a_scenario_of_ricls_own_says_so():
    assert scenarios.get("ch2-mds-plausible").caption("position")["thesis"].startswith("ricl's scenario")
    assert scenarios.get("cbf-keepout").caption("solve_times")["thesis"] == "ricl, no thesis figure"


def _all_claim_ids() -> set:
    return {c.id for s in scenarios.SCENARIOS.values() for c in s._mod().CLAIMS}


def test_every_entry_of_the_deviations_index_is_found_and_names_real_claims():
    found = deviations.entries()
    idx = deviations.index()
    assert idx and set(idx) <= _all_claim_ids()
    for cid, names in idx.items():
        for n in names:
            assert deviations.href(n, found), (cid, n)


def test_the_deviations_page_has_every_anchor_it_links_to():
    page = deviations.page("deviations", STYLE)
    anchors = set(re.findall(r"id='([^']+)'", page))
    for target in re.findall(r"href='deviations\.html#([^']+)'", page):
        assert target in anchors
    assert len(anchors) >= len(deviations.entries())
    assert "<table>" in page and "<li>" in page


def test_a_fault_in_the_index_is_caught():
    """An index row that names no heading resolves to nothing (the test above would fail on it)."""
    doc = deviations.text()
    assert deviations.links("ch5.velocity-limits", doc)[0][1].startswith("deviations.html#figs-5-8")
    doc = doc.replace("| Figs. 5.8–5.9: the unconstrained violation |", "| Figs. 5.8: nowhere |")
    assert deviations.links("ch5.velocity-limits", doc) == [("Figs. 5.8: nowhere", None)]


def test_settled_iterate():
    assert printed._settled([5.0, 3.0, 2.0, 1.005, 1.0]) == 4
    assert printed._settled([1.0, 1.0]) == 1
    assert printed._settled([3.0, 1.0]) == 2


def test_printed_model_form():
    assert printed._model({"damping": [[0.994]], "stiffness": [[0.414]], "feedforward": [[0.044]]}) == \
        "f = -0.994x' - 0.414x + 0.044x_d"
    assert printed._model({"damping": None, "stiffness": [[0.414]], "feedforward": [[0.698]]}) == \
        "f = -0.414x + 0.698x_d"


def _png_size(path):
    with open(path, "rb") as f:
        head = f.read(26)
    return struct.unpack(">II", head[16:24]), head[25]   # (width, height), colour type (3: palette)


@pytest.fixture(scope="module")
def rep(tmp_path_factory):
    out = tmp_path_factory.mktemp("rep") / "report"
    return out, report.write(["ch2-ds"], out, workers=1)


def test_report_pages_explain_themselves(rep):
    out, index = rep
    entry = index["scenarios"][0]
    page = (out / "index.html").read_text()
    assert page.count("<figcaption>") == len(entry["figures"]) == 3
    assert "Fig. 2.10" in page and "Fig. 2.12" in page
    for v in entry["claims"]:
        assert v["statement"] and v["statement"] in page.replace("&#x27;", "'")
    for doc in deviations.PAGES:
        assert (out / f"{doc}.html").stat().st_size > 1000 and (out / f"{doc}.md").exists()
    assert "href='deviations.html'" in page


def test_the_thesis_numbers_stand_beside_ricls(rep):
    out, index = rep
    rows = {r["quantity"]: r for r in index["scenarios"][0]["printed"]}
    lqr = rows["optimal impedance model from known A, B (LQR)"]
    assert lqr["thesis"] == "f = -0.41x + 0.70x_d"
    k, c = map(float, re.match(r"f = -([\d.]+)x \+ ([\d.]+)x_d", lqr["ricl"]).groups())
    s = index["scenarios"][0]["summary"]["impedance_lqr"]
    assert (k, c) == (round(s["stiffness"][0][0], 3), round(s["feedforward"][0][0], 3))
    assert "The thesis's printed numbers" in (out / "index.md").read_text()
    assert "0.70x_d" in (out / "index.html").read_text()


def test_figures_are_twice_the_pixels_in_a_palette(rep):
    out, index = rep
    for f in index["scenarios"][0]["figures"]:
        (w, h), colour = _png_size(out / f)
        assert w >= 2 * 640 and colour == 3, (f, w, colour)


def test_a_missing_part_reads_not_available():
    rows = printed.rows("ch3-experiment", object(), {"V": [3.0, 2.0]})
    assert rows[0]["ricl"].startswith("iterate 2 of 2") and rows[1]["ricl"].startswith("not available")


# -- the figures docs/deviations.md quotes from a report ------------------------------------------------------------
def _index() -> dict:
    return {"statement_counts": {"total": 30}, "root_causes": [{"id": "d1", "explains": ["a", "b"]}],
            "scenarios": [{"name": "s1", "claims": [{"id": "x.y", "numbers": {"gap": 0.0164}}],
                           "summary": {"v": [1.0, -0.246], "n": 12323}}]}


def test_quoted_figures_are_filled_from_the_report_and_a_stale_one_is_caught():
    doc = ("total <!-- run:@:statement_counts.total -->29<!-- /run -->, gap <!-- run:s1:claims[x.y].numbers.gap %.2g "
           "-->1.6<!-- /run --> %, <!-- run:s1:summary.v.1 neg.3g -->0.246<!-- /run --> m, <!-- run:s1:summary.n , "
           "-->12,323<!-- /run --> steps, <!-- run:@:root_causes[d1].explains len -->2<!-- /run -->, "
           "<!-- run:s2:summary.v -->1<!-- /run -->")
    filled, changed, missing = deviations.fill(doc, _index())
    assert changed == [("@:statement_counts.total", "29", "30")] and missing == ["s2:summary.v"]
    assert "-->30<!--" in filled and deviations.unmarked(filled).startswith("total 30, gap 1.6 %, 0.246 m, 12,323")
    assert deviations.fill(filled, _index())[1] == []


def test_the_shipped_deviations_quote_a_report_by_valid_sources():
    """Every marked figure's source parses, and the shipped text renders without its markers."""
    doc = deviations.text()
    marks = deviations.MARK.findall(doc)
    assert len(marks) >= 50
    for src, spec, _ in marks:
        assert re.fullmatch(r"(@|[a-z0-9-]+):[\w.\[\]-]+", src), src
        assert spec in ("", "sum", "len", ",") or re.fullmatch(r"(neg)?%?\.\d[gf]", spec), (src, spec)
    assert "<!--" not in deviations.page("deviations", STYLE)


REPORT = Path(os.environ.get("RICL_REPORT", Path(__file__).resolve().parents[1] / "report" / "report.json"))


@pytest.mark.skipif(not REPORT.is_file(), reason=f"no report at {REPORT} (the README's first line writes it; "
                                                 "RICL_REPORT names another)")
def test_docs_deviations_quotes_the_report_it_cites():
    """docs/deviations.md's figures equal those of the report the README's first line wrote (in CI: this
    commit's): a figure that differs or that the report lacks fails; the update command regenerates them."""
    from ricl.verify.report.deviations import main

    root = Path(__file__).resolve().parents[1]
    assert main(["check", str(root / "docs" / "deviations.md"), str(REPORT)]) == 0, (
        "regenerate: python -m ricl.verify.report.deviations update docs/deviations.md report/report.json")
