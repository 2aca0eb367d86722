"""Sim-to-real comparison (``evlc-sim compare A [B] --out DIR``).

The same statistics (:func:`~evlc_sim.evaluation.stats.sequence_stats`, streamed window by window) and
the same localization (baseline and CMax) on two sequence folders, synthetic or real, read through
:class:`~evlc_sim.io.sequence.Sequence`; the differences as a table (``compare.md``, ``compare.json``) and
overlaid plots (``compare.png``). With one folder, its numbers against the paper's published ones for its
cell (from ``sequence.yaml``, or ``cell`` for a real recording).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import EvlcError
from ..io.atomic import atomic_path, atomic_write_text
from . import paper
from .paper import Cell, cell_of
from .report import md_table
from .stats import StatsConfig, sequence_stats

#: Relative and absolute tolerance under which two values count as the same (rounding of the real
#: release's float timestamps and pose matrices).
REL_TOL, ABS_TOL = 1e-6, 1e-6


def _measure(path: str | Path, calibration, localize: bool, cfg: StatsConfig) -> dict[str, Any]:
    import warnings

    from ..io.sequence import Sequence
    from .runs import run_methods

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the loader's decisions are kept in the notes
        with Sequence.open(path, calibration=calibration) as seq:
            st = sequence_stats(seq, cfg)
            loc = {m: r["summary"] for m, r in run_methods(seq).items()} if localize and seq.led_map else {}
            return {"name": seq.name, "cell": cell_of(seq), "stats": st, "localization": loc,
                    "notes": list(dict.fromkeys(seq.notes))}


def _rows(m: dict[str, Any]) -> dict[str, float | None]:
    """The compared scalars of one measured sequence, by row name."""
    s = m["stats"]
    bs = s["by_source"] or {}
    blob = s["blob_vs_distance"]
    out: dict[str, float | None] = {
        "duration [s]": s["duration_s"], "events": float(s["events"]), "event rate [Mev/s]": s["event_rate_mev_s"],
        "ON fraction": s["on_fraction"],
        "LED events [Mev/s]": bs.get("led", {}).get("mev_s"), "scene events [Mev/s]": bs.get("scene", {}).get("mev_s"),
        "noise events [Mev/s]": bs.get("noise", {}).get("mev_s"),
        "inter-event interval at LED pixels, median [us]": s["iei_at_led"]["median"],
        "events per LED edge (ON burst), mean": s["events_per_edge"]["mean"],
        "events per LED edge (ON burst), median": s["events_per_edge"]["median"],
        "ON burst length, median [us]": s["on_burst_us"]["median"],
        "OFF tail length, median [us]": s["off_tail_us"]["median"],
        "OFF tail length, mean [us]": s["off_tail_us"]["mean"],
        "LED box side, median over boxes [px]": (float(np.average([b["box_px"] for b in blob],
                                                                  weights=[b["boxes"] for b in blob]))
                                                 if blob else None),
        "frames": float(s["frames"]), "annotation boxes": float(s["annotation_boxes"]),
    }
    for meth, r in m["localization"].items():
        out[f"{meth}: detection rate"] = r["detection_rate"]
        out[f"{meth}: pose error L1 mean [m]"] = r["error_l1_m"]["mean"]
        out[f"{meth}: pose error L1 median [m]"] = r["error_l1_m"]["median"]
    return out


def _same(a: float | None, b: float | None) -> bool | None:
    if a is None or b is None:
        return None
    return abs(a - b) <= REL_TOL * max(abs(a), abs(b)) + ABS_TOL


def _paper_rows(cell: Cell) -> dict[str, float | None]:
    """The paper's published numbers for a cell, by the row names of :func:`_rows`."""
    out: dict[str, float | None] = {}
    d = paper.dataset_row(cell.motion, cell.sensitivity)
    if d:
        out["event rate [Mev/s]"] = d["event_rate_mev_s"]
    for meth in ("baseline", "cmax"):
        v = paper.detection_value(cell.motion, meth, cell.sensitivity, cell.lux)
        if v:
            out[f"{meth}: detection rate"] = v["dr"]
            out[f"{meth}: pose error L1 mean [m]"] = v["pose_m"]
    if cell.motion == "rotation" and cell.lux == 1200:
        e = paper.events_vs_frames_rows(cell.sensitivity).get("event")
        if e:
            out["cmax: pose error L1 median [m]"] = e["median_m"]
    return out


def _plot(ma: dict[str, Any], mb: dict[str, Any] | None, pa: dict[str, float | None] | None, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(10, 7))
    sides = [(ma, "C0", f"A: {ma['name']}")] + ([(mb, "C1", f"B: {mb['name']}")] if mb else [])
    for m, col, lab in sides:
        s = m["stats"]
        axes[0, 0].plot(s["rate"]["t_s"], s["rate"]["mev_s"], color=col, lw=0.8, label=lab)
        e = np.array(s["iei_at_led"]["edges_us"])
        axes[0, 1].stairs(s["iei_at_led"]["counts"], e, color=col, label=lab)
        bl = s["blob_vs_distance"]
        axes[1, 0].plot([b["distance_m"] for b in bl], [b["box_px"] for b in bl], "o-", color=col, label=lab)
        loc = m["localization"]
        axes[1, 1].bar([f"{k}\n{lab[:1]}" for k in loc], [v["detection_rate"] or 0 for v in loc.values()],
                       color=col, alpha=0.7, label=lab)
    if pa and pa.get("event rate [Mev/s]") is not None:
        axes[0, 0].axhline(pa["event rate [Mev/s]"], color="k", ls="--", label="paper (Table 1)")
    axes[0, 0].set(xlabel="time [s]", ylabel="event rate [Mev/s]", title="event rate over time")
    axes[0, 1].set(xscale="log", xlabel="interval [us]", ylabel="count", title="inter-event intervals at LED pixels")
    axes[1, 0].set(xlabel="camera-LED distance [m]", ylabel="box side [px]", title="LED blob size against distance")
    axes[1, 1].set(ylabel="detection rate", title="detection rate", ylim=(0, 1.05))
    for ax in axes.flat:
        ax.legend(fontsize=7)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)


def compare(a: str | Path, b: str | Path | None, out: str | Path, *, cell: str | None = None,
            calibration_a=None, calibration_b=None, localize: bool = True,
            cfg: StatsConfig | None = None) -> dict[str, Any]:
    """Compare two sequence folders, or one with the paper; writes ``out/compare.{md,json,png}``.

    Args:
        a: a sequence folder.
        b: another one, or None to compare ``a`` with the paper's numbers for its cell.
        out: output folder.
        cell: ``motion/sensitivity/lux`` of ``a`` when it is a real recording (no ``sequence.yaml``).
        calibration_a: calibration file of ``a`` (else the folder's or the documented default).
        calibration_b: calibration file of ``b``.
        localize: also run the localization (detection rate and pose error).
        cfg: statistics parameters.

    Returns:
        ``{"rows": [{"statistic", "a", "b", "difference", "same"}], "differences": [names], ...}``.

    Raises:
        EvlcError: if a folder is not a sequence, or one folder is given without a known cell.
    """
    cfg = cfg or StatsConfig()
    out = Path(out)
    ma = _measure(a, calibration_a, localize, cfg)
    mb = _measure(b, calibration_b, localize, cfg) if b is not None else None
    pa = None
    if mb is None:
        c = Cell.parse(cell) if cell else ma["cell"]
        if c is None:
            raise EvlcError(f"{a}: a real recording has no cell in sequence.yaml; give it, e.g. --cell rotation/high/1200")
        pa = _paper_rows(c)
        ra, rb = _rows(ma), pa
        b_label = f"paper ({c.name})"
    else:
        ra, rb = _rows(ma), _rows(mb)
        b_label = f"B: {mb['name']}"
    rows = []
    for k in list(ra) + [k for k in rb if k not in ra]:
        va, vb = ra.get(k), rb.get(k)
        if mb is None and vb is None:
            continue
        same = _same(va, vb)
        rows.append({"statistic": k, "a": va, "b": vb,
                     "difference": (va - vb) if same is not None else None,
                     "relative": ((va - vb) / abs(vb)) if same is not None and vb else None, "same": same})
    diffs = [r["statistic"] for r in rows if r["same"] is False]
    md = (f"# compare\n\nA: `{a}`\n\nB: {f'`{b}`' if b is not None else b_label}\n\n" +
          md_table(["statistic", "A", b_label, "A - B", "(A - B) / B", "same"],
                   [[r["statistic"], r["a"], r["b"], r["difference"], r["relative"],
                     {True: "same", False: "DIFFERENT", None: "n/a"}[r["same"]]] for r in rows], nd=4) +
          f"\n{len(diffs)} of {len(rows)} statistics differ beyond rounding (relative {REL_TOL:g}, absolute "
          f"{ABS_TOL:g}).\n")
    for side, m in (("A", ma), ("B", mb)):
        if m and m["notes"]:
            md += f"\nLoader notes on {side}:\n\n" + "".join(f"- {n}\n" for n in m["notes"])
    out.mkdir(parents=True, exist_ok=True)
    res = {"a": str(a), "b": str(b) if b is not None else b_label, "rows": rows, "differences": diffs,
           "notes": {"a": ma["notes"], "b": mb["notes"] if mb else []}}
    atomic_write_text(out / "compare.md", md)
    atomic_write_text(out / "compare.json", json.dumps(res, indent=1) + "\n")
    _plot(ma, mb, pa, out / "compare.png")
    res["md"] = md
    return res
