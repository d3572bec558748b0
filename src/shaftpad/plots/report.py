"""A verification report of one case as one self-contained HTML file.

:func:`report_html` takes what a reviewer asks for — the run, its FV–kernel comparison,
the grid and tolerance convergence studies (:mod:`shaftpad.analysis.studies.convergence`), the
parameters in both forms, provenance and the citation — and writes it as HTML with every
figure embedded as a PNG data URI, so the file opens anywhere, offline, alone. Sections
have ``id`` attributes (``run``, ``comparison``, ``convergence``, ``parameters``,
``provenance``) for tests and links.
"""

from __future__ import annotations

import base64
import dataclasses
import html
import io
from collections.abc import Sequence
from typing import Any

import matplotlib as mpl
import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from shaftpad.io.provenance import REFERENCES, source
from shaftpad.model.parameters import Parameters
from shaftpad.plots.style import STYLE

__all__ = ["SECTIONS", "figure_uri", "report_html"]

#: the report's sections: id → heading
SECTIONS = {
    "run": "The run",
    "comparison": "Finite volumes against the Green's-function solution",
    "convergence": "Grid and tolerance convergence",
    "parameters": "Parameters",
    "provenance": "Provenance and citation",
}

_CSS = """
body { font-family: system-ui, sans-serif; max-width: 60rem; margin: 2rem auto;
       padding: 0 1rem; color: #111; line-height: 1.4; }
h1 { font-size: 1.6rem; } h2 { border-bottom: 1px solid #ccc; margin-top: 2.2rem; }
table { border-collapse: collapse; margin: 0.8rem 0; font-size: 0.9rem; }
th, td { border: 1px solid #ccc; padding: 0.2rem 0.5rem; text-align: left; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
img { max-width: 100%; height: auto; display: block; margin: 0.8rem 0; }
.pass { color: #007A33; font-weight: bold; } .fail { color: #B00020; font-weight: bold; }
pre { background: #f5f5f5; padding: 0.6rem; overflow-x: auto; font-size: 0.85rem; }
"""

#: the citation of the software and the references of the model
CITATION = (
    "shaftpad (see CITATION.cff). The model: " + REFERENCES + ". The switching rules: "
    "R. I. Leine, D. H. van Campen, A. de Kraker, L. van den Steen, Stick-slip vibrations "
    "induced by alternate friction models, Nonlinear Dynamics 16 (1998) 41–54, "
    "doi:10.1023/A:1008289604683.")


def figure_uri(fig: Figure, dpi: int = 110) -> str:
    """``fig`` as a ``data:image/png;base64,…`` URI (the report embeds every figure)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig)  # a Figure made without pyplot has no canvas yet
    buffer = io.BytesIO()
    with mpl.rc_context(STYLE):  # "CN" colours resolve when drawn
        fig.savefig(buffer, format="png", dpi=dpi)
    return "data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode("ascii")


def _num(value: Any) -> str:
    if isinstance(value, float | np.floating):
        return "—" if not np.isfinite(value) else f"{float(value):.6g}"
    return html.escape(str(value))


def _table(header: Sequence[str], rows: Sequence[Sequence[Any]], cls: str = "") -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join(
        "<tr>" + "".join(
            f'<td class="num">{_num(c)}</td>' if isinstance(c, int | float | np.number)
            and not isinstance(c, bool) else f"<td>{_num(c)}</td>" for c in row) + "</tr>"
        for row in rows)
    return f'<table class="{cls}"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


def _img(fig: Figure, alt: str) -> str:
    return f'<img alt="{html.escape(alt)}" src="{figure_uri(fig)}">'


def _convergence(study: Any) -> str:
    what = ("cells" if study.setting == "n_cells" else "rtol")
    header = ["quantity", *(f"{what} = {v:g}" for v in study.values), "observed order",
              "|finest − next|", "extrapolated"]
    rows = [[name, *q, study.orders[name], study.finest_error[name],
             study.extrapolated(name)] for name, q in study.quantities.items()]
    return (f"<h3>{'Grid' if study.setting == 'n_cells' else 'Tolerance'}: {what} refined "
            f"by {study.ratio:g}</h3>" + _table(header, rows, "convergence"))


def report_html(ds: xr.Dataset, figures: Sequence[tuple[str, Figure]], comparison: Any,
                comparison_figure: Figure, studies: Sequence[Any], params: Parameters,
                physical: Any = None, title: str = "", command: str = "") -> str:
    """The report as one HTML document.

    Parameters
    ----------
    ds
        The run (its switch table and provenance attributes are shown).
    figures
        (caption, Figure) of the run.
    comparison, comparison_figure
        A :class:`shaftpad.analysis.studies.compare.Comparison` and its figure.
    studies
        :class:`shaftpad.analysis.studies.convergence.ConvergenceStudy` objects.
    params, physical
        The dimensionless parameters and, for a case with a ``[physical]`` table, the SI
        ones (:class:`shaftpad.model.units.PhysicalParameters`).
    """
    parts = [f"<h1>shaftpad verification report{': ' + html.escape(title) if title else ''}"
             "</h1>"]
    if command:
        parts.append(f"<p>Made by <code>{html.escape(command)}</code>.</p>")
    # the run
    events = [[k + 1, float(t), int(a), int(b)] for k, (t, a, b) in enumerate(zip(
        ds["event_time"].values, ds["event_mode_before"].values,
        ds["event_mode_after"].values, strict=True))]
    modes = ds["mode"].attrs.get("flag_meanings", "").split()
    events = [[k, t, modes[a] if a < len(modes) else a, modes[b] if b < len(modes) else b]
              for k, t, a, b in events]
    run = [f'<section id="run"><h2>{SECTIONS["run"]}</h2>',
           f"<p>Method {html.escape(str(ds.attrs.get('method')))}, status "
           f"{html.escape(str(ds.attrs.get('status')))}, {len(events)} switches; largest "
           f"pressure {float(ds.pressure.max()):.6g} at τ = "
           f"{float(ds.tau.values[int(np.argmax(ds.pressure.values))]):.6g}.</p>",
           _table(["switch", "τ", "from", "to"], events, "events")]
    run += [_img(fig, caption) + f"<p>{html.escape(caption)}</p>" for caption, fig in figures]
    parts.append("".join(run) + "</section>")
    # the comparison
    verdict = ('<span class="pass">AGREE</span>' if comparison.passed
               else '<span class="fail">DISAGREE</span>')
    parts.append(
        f'<section id="comparison"><h2>{SECTIONS["comparison"]}</h2><p>{verdict} at '
        f"tolerance {comparison.tolerance:g} of each variable's range.</p>"
        f"<pre>{html.escape(comparison.table(None))}</pre>"
        + _img(comparison_figure, "FV against kernel") + "</section>")
    # convergence
    parts.append(
        f'<section id="convergence"><h2>{SECTIONS["convergence"]}</h2><p>Each study runs '
        "the case on three refined settings; the observed order is "
        "log(|q₁ − q₂|/|q₂ − q₃|)/log r (second order expected in the cell size; “—” where "
        "the differences do not shrink: converged to round-off or not yet asymptotic).</p>"
        + "".join(_convergence(s) for s in studies) + "</section>")
    # parameters, both forms
    rows = [[f.name, getattr(params, f.name), f.metadata["units"], f.metadata["doc"]]
            for f in dataclasses.fields(Parameters)]
    section = [f'<section id="parameters"><h2>{SECTIONS["parameters"]}</h2>',
               "<h3>Dimensionless</h3>",
               _table(["name", "value", "units", "meaning"], rows, "dimensionless")]
    if physical is not None:
        si = [[f.name, getattr(physical, f.name), f.metadata["units"], f.metadata["doc"]]
              for f in dataclasses.fields(physical)]
        section += ["<h3>SI (the case's [physical] table)</h3>",
                    _table(["name", "value", "units", "meaning"], si, "si")]
    parts.append("".join(section) + "</section>")
    # provenance
    attrs = ds.attrs
    prov = [["source", source()], ["history", attrs.get("history", "")],
            ["date_created", attrs.get("date_created", "")],
            ["shaftpad_version", attrs.get("shaftpad_version", "")]]
    parts.append(f'<section id="provenance"><h2>{SECTIONS["provenance"]}</h2>'
                 + _table(["", ""], prov, "provenance")
                 + f"<p>Cite: {html.escape(CITATION)}</p></section>")
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>shaftpad report {html.escape(title)}</title><style>{_CSS}</style>"
            "</head><body>" + "\n".join(parts) + "</body></html>\n")
