"""The paper's numbers kept as package data agree with the paper's .tex (parsed here, so they cannot drift)."""

import os
import re
from pathlib import Path

import pytest

from evlc_sim.evaluation import paper

TEX = Path(os.environ.get("EVLC_PAPER_TEX", "/work/shared/seeds/evlc-paper.tex"))
pytestmark = pytest.mark.skipif(not TEX.is_file(), reason=f"the paper's .tex is not at {TEX} (set EVLC_PAPER_TEX)")


def _tabular(label: str) -> list[list[str]]:
    """Rows (cells, LaTeX markup stripped) of the tabular of the table holding ``\\label{label}``."""
    text = TEX.read_text()
    i = text.index(f"\\label{{{label}}}")
    start = text.rfind("\\begin{table", 0, i)
    body = text[text.index("\\midrule", start):text.index("\\end{tabular}", start)]
    rows = []
    for line in body.replace("\\midrule", "").replace("\\bottomrule", "").split("\\\\"):
        cells = [re.sub(r"\\(text|bnum|textbf|multirow)\{|\{\d+\}\{\*\}|[{}&]", " ", c).strip()
                 for c in line.split("&")]
        if any(cells):
            rows.append(cells)
    return rows


def _numbers(cells: list[str]) -> list[float | None]:
    out = []
    for c in cells:
        if "novalue" in c:
            out.append(None)
        else:
            out += [float(x) for x in re.findall(r"\d+\.\d+|\d+", c)]
    return out


def test_detection_table_matches_the_tex():
    rows = _tabular("tab:detection")
    by = {}
    motion = None
    for cells in rows:
        head = " ".join(cells[:2])
        m = re.search(r"Translation\(Z\)|Translation\(XYZ\)|Rotation", head)
        if m:
            motion = {"Translation(Z)": "translation-z", "Translation(XYZ)": "translation-xyz",
                      "Rotation": "rotation"}[m.group(0)]
        method = "baseline" if "Baseline" in head else "cmax" if "Ours" in head else None
        if method is None:
            continue
        vals = [v for c in cells[2:] for v in _numbers([c])]
        assert len(vals) == 12, (motion, method, vals)
        by[(motion, method)] = vals
    assert len(by) == 6
    checked = 0
    for (motion, method), vals in by.items():
        for k, (s, lux) in enumerate((s, lux) for s in ("high", "medium", "low") for lux in (1200, 600)):
            v = paper.detection_value(motion, method, s, lux)
            assert v["dr"] == vals[2 * k] and v["pose_m"] == vals[2 * k + 1], (motion, method, s, lux)
            checked += 1
    assert checked == 36


def test_events_vs_frames_table_matches_the_tex():
    rows = _tabular("tab:arucoVsEvent")
    sens = {"H": "high", "M": "medium", "L": "low"}
    current = None
    got = 0
    for cells in rows:
        name = cells[0]
        if name.startswith("Event"):
            current = sens[re.search(r"\((\w)\)", name).group(1)]
            src = "event"
        elif name.startswith("Frame"):
            src = "frame"
        else:
            continue
        det, mean, median = _numbers(cells[1:])
        r = paper.events_vs_frames_rows(current)[src]
        assert (r["detected_frames"], r["mean_m"], r["median_m"]) == (det, mean, median)
        got += 1
    assert got == 6


def test_dataset_table_matches_the_tex():
    rows = _tabular("tab:dataset")
    motion = None
    got = 0
    for cells in rows:
        if cells[0] and cells[0] != "Total":
            motion = cells[0].lower()
        if cells[0] == "Total":
            continue
        s = cells[2].lower()
        seqs, dur, ev, frames, ann = cells[3:8]
        r = paper.dataset_row(motion, s)
        assert r["sequences"] == int(seqs) and abs(r["duration_s"] - float(dur)) < 1e-9
        assert r["events"] == int(ev.rstrip("M")) * 1_000_000
        assert (r["frames"], r["annotations"]) == (int(frames), int(ann))
        assert r["event_rate_mev_s"] == pytest.approx(int(ev.rstrip("M")) / float(dur))
        got += 1
    assert got == 12
