"""Rich tables of the spec commands (vertices, cover, design, check), from report dicts.

Every table is built to be read at 80 columns, in a terminal and when piped: no box
rules between columns, titles printed as their own line (they never wrap inside a
narrow table), cells that wrap between words and never end in ``…``, long notes as
numbered footnotes under their table. ``check`` prints a summary (one line per test
and the verdict line with the numbers) unless asked for ``verbose`` detail.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any, Literal

from rich import box
from rich.console import Console
from rich.table import Table
from rich.text import Text

from lpvtool.numerics.rounding import bound_text
from lpvtool.render.style import STATUS_STYLE, number_text

__all__ = [
    "VERDICT_STYLE",
    "borderless_table",
    "render_check",
    "render_cover",
    "render_design",
    "render_vertices",
    "summary_table",
    "verdict_line",
]

VERDICT_STYLE = {
    "certified": "bold green",
    "conditions_infeasible": "bold yellow",
    "refuted": "bold red",
    "inconclusive": "bold yellow",
}


def _apart(
    x: float,
    *others: float | None,
    toward: Literal["down", "up"] | None = None,
    exact: bool = False,
) -> str:
    """``x`` with the fewest significant digits (at least 4) that tell it from ``others``.

    ``toward``: round down (a lower bound) or up (an upper bound) instead of to nearest;
    ``exact``: only a text that reads back as ``x`` (a number the user gave).
    """
    rivals = [float(o) for o in others if o is not None and float(o) != float(x)]
    for digits in range(4, 18):
        text = format(x, f".{digits}g")
        if exact and float(text) != x:
            continue
        if all(text != format(o, f".{digits}g") for o in rivals):
            return bound_text(x, digits, toward)
    return repr(float(x))


def _matrix(m: Any) -> str:
    if m is None:
        return "–"
    return "\n".join("[" + ", ".join(number_text(v) for v in row) + "]" for row in m)


def _theta(theta: dict[str, float]) -> str:
    return ", ".join(f"{k}={v:g}" for k, v in theta.items())


def borderless_table(*columns: str | tuple[str, str]) -> Table:
    """A borderless table: a header rule, two spaces between columns, cells that fold."""
    t = Table(
        box=box.SIMPLE_HEAD,
        show_edge=False,
        pad_edge=False,
        padding=(0, 1, 0, 0),
        header_style="bold",
    )
    for c in columns:
        name, justify = (c, "left") if isinstance(c, str) else c
        t.add_column(name, justify=justify, overflow="fold")  # type: ignore[arg-type]
    return t


def _title(console: Console, title: str, *, first: bool = False) -> None:
    """A section's title on its own line, after a blank line unless it opens the output."""
    if not first:
        console.print()
    console.print(Text(title, style="bold"))


def _notes(console: Console, notes: Iterable[str], *, style: str = "") -> None:
    for note in notes:
        console.print(Text(note, style=style))


def _fits(console: Console, table: Table) -> bool:
    """Whether every cell of ``table`` can be shown whole within the console's width."""
    from rich.measure import Measurement

    return Measurement.get(console, console.options, table).minimum <= console.width


# -- vertices, dependence, cover, design ------------------------------------------------


def _vertices(report: dict[str, Any], console: Console, *, first: bool) -> None:
    _title(console, "Vertices, in eq. (8) order (θ_1 varies fastest)", first=first)
    names = [p["name"] for p in report["parameters"]]
    t = borderless_table(("#", "right"), *((n, "right") for n in names))
    for v in report["vertices"]:
        t.add_row(str(v["index"]), *(f"{x:g}" for x in v["theta"].values()))
    if _fits(console, t):
        console.print(t)
        return
    for v in report["vertices"]:  # many parameters: one line per vertex
        console.print(Text(f"{v['index']:>4}  {_theta(v['theta'])}"))


def _dependence(report: dict[str, Any], console: Console) -> None:
    _title(console, "Dependence on θ")
    t = borderless_table("matrix", "class", "on", "denominator d(θ)", "d at vertices")
    for name, d in report["dependence"].items():
        t.add_row(
            name,
            d["kind"],
            ", ".join(d["parameters"]) or "–",
            Text(d.get("denominator", "–")),
            d.get("denominator_sign", "–"),
        )
    console.print(t)


def render_vertices(report: dict[str, Any], console: Console, *, first: bool = True) -> None:
    """Vertices and dependence classes (``first``: they open the output, no blank line)."""
    _vertices(report, console, first=first)
    _dependence(report, console)
    line = _time_line(report)
    if line is not None:
        console.print(line)


def _time_line(report: dict[str, Any]) -> Text | None:
    """For a discrete plant: the model shown is x[k+1] = A x[k] + B u[k], and how it was made."""
    time = report.get("time")
    if not time:
        return None
    made = _discretisation_text(report)
    what = (
        "the model (and its dependence) is the polynomial A_d, B_d, B_w,d" + made
        if made
        else "the plant as declared"
    )
    return Text(
        f"discrete time, Ts = {time['sample_time']:g} s (x[k+1] = A x[k] + B u[k]), rates per "
        f"step: {what}",
        style="dim",
    )


def render_cover(report: dict[str, Any], console: Console) -> None:
    """The fictitious parameters, the rewritten matrices and the new vertices."""
    cov = report["covering"]
    _title(console, "Fictitious parameters (Remark 2.1.1)", first=True)
    t = borderless_table("name", "expression", ("min", "right"), ("max", "right"), "source")
    for f in cov["fictitious_parameters"]:
        t.add_row(
            f["name"],
            Text(f["expression"]),
            f"{f['min']:.10g}",
            f"{f['max']:.10g}",
            "declared" if f["declared"] else "automatic",
        )
    if cov["fictitious_parameters"]:
        console.print(t)
    else:
        console.print(Text("none: every term is multi-affine already"))
    _notes(
        console,
        [
            f"scheduling coordinates: ({', '.join(cov['coordinates'])}); dropped: "
            f"{', '.join(cov['dropped']) or 'none'}; {cov['n_vertices']} vertices "
            f"(the original box had {cov['original_vertices']})",
            f"bounds: {cov['bounds']}. Note: {cov['conservative']}.",
        ],
    )
    _title(console, "Matrices in the scheduling coordinates")
    m = borderless_table("matrix", "entries")
    for name, rows in report["matrices"].items():
        m.add_row(name, Text("\n".join("[" + ", ".join(r) + "]" for r in rows)))
    console.print(m)
    render_vertices(report, console, first=False)


def _gains(report: dict[str, Any], console: Console) -> None:
    d = report["design"]
    _title(console, f"Vertex gains ({d['method']})")
    console.print(Text(d["law"], style="dim"))
    t = borderless_table("#", "K_i", "poles of A_i − B_i K_i")
    notes = []
    for v in d["vertices"]:
        mark = ""
        if v["note"]:
            notes.append(v["note"])
            mark = f" [{len(notes)}]"
        t.add_row(
            str(v["index"]) + mark,
            _matrix(v["K"]),
            ", ".join(number_text(p) for p in v["closed_loop_poles"]),
        )
    console.print(t)
    _notes(console, (f"[{i}] {n}" for i, n in enumerate(notes, 1)), style="dim")
    syn = report.get("synthesis")
    if syn:
        _render_synthesis(syn.get("result", syn), console)


def _render_synthesis(res: dict[str, Any], console: Console) -> None:
    """The synthesis problem that produced the gains, and its own (re-verified) values."""
    p = res["problem"]
    values = ", ".join(
        f"{k} = {number_text(res[k])}" for k in ("gamma", "cost", "decay") if res.get(k) is not None
    )
    console.print(
        f"synthesis ({p['objective']}): {p['theorem']}; {p['conditions']} conditions "
        f"({p['n_lmis']} LMIs); gain bound: {p['gain_bound']}",
        highlight=False,
    )
    if p.get("refinement"):
        console.print(f"   {p['refinement']['text']}", highlight=False)
    console.print(
        f"   {values or 'no value'}; ‖K_i‖₂ = "
        + ", ".join(number_text(g) for g in res["gain_norms"])
        + f"; {res['message']}",
        highlight=False,
    )
    for warning in res.get("warnings") or ():
        line = Text("warning: ", style="bold yellow")
        line.append(warning)
        console.print(line, highlight=False)


def _render_comparison(syn: dict[str, Any], console: Console) -> None:
    """The synthesised design beside the spec's LQR design, both certified by check.

    One row per quantity and one column per design, so that it reads at 80 columns.
    """
    t = Table(title="Synthesis beside LQR (both certified by check)", title_justify="left")
    designs = [(k, syn.get(k) or {}) for k in ("lqr", "synthesis")]
    t.add_column("")
    for key, _ in designs:
        t.add_column(key)

    def cell(d: dict[str, Any], what: str) -> str:
        if "error" in d:
            return d["error"] if what == "verdict" else ""
        poles, norms = d["vertex_poles"], d["gain_norms"]
        real_parts = f"{number_text(poles['min_real'])} to {number_text(poles['max_real'])}"
        return {
            "verdict": d["verdict"],
            "γ certified": _bound(d["gamma_certified"], "up"),
            "γ frozen": _bound(d["gamma_frozen"], "down"),
            "Re λ (vertices)": real_parts,
            "max |λ|": number_text(poles["max_abs"]),
            "‖K_i‖₂": f"{number_text(norms['min'])} to {number_text(norms['max'])}",
        }[what]

    for what in ("verdict", "γ certified", "γ frozen", "Re λ (vertices)", "max |λ|", "‖K_i‖₂"):
        t.add_row(what, *(cell(d, what) for _, d in designs))
    console.print(t)
    problem = syn.get("problem") or {}
    if problem.get("refinement"):  # the synthesis LMIs: refined cells, or today's kept
        console.print(f"synthesis LMIs: {problem['refinement']['text']}", highlight=False)


def render_design(report: dict[str, Any], console: Console, *, first: bool = True) -> None:
    """Vertices, dependence and the vertex gains with their closed-loop poles."""
    render_vertices(report, console, first=first)
    _gains(report, console)


# -- check ---------------------------------------------------------------------------


def _name_cell(name: str) -> Text:
    """A test's name; ``family.variant`` stacked on two lines, so the column stays narrow."""
    head, dot, tail = name.partition(".")
    return Text(f"{head}\n  .{tail}" if dot else name)


def _bound(x: float | None, toward: Literal["down", "up"]) -> str:
    """A bound of a report, 4 digits, rounded so that it stays a bound; None as ``–``."""
    return "–" if x is None else bound_text(float(x), 4, toward)


def _result_cell(x: dict[str, Any]) -> str:
    # rounded so as to stay bounds: γ_min up (an upper bound), a verified margin down
    if x.get("gamma_min") is not None:
        return f"γ_min {bound_text(float(x['gamma_min']), 4, 'up')}"
    margin = x.get("margin")
    if margin is not None:
        if margin > 0 and x["status"] not in ("certified", "vertex_only"):
            return "–"  # a positive margin of an unverified or refuted test is solver noise
        return f"margin {bound_text(float(margin), 3, 'down')}"
    return "–"


def _grid_cell(x: dict[str, Any]) -> Text:
    """The grid check: ✓ only under a certified test (a mark means pass or fail)."""
    g = x.get("grid") or x.get("grid_gamma_min")
    if not g:
        return Text("–")
    if not g["passed"]:
        return Text(f"✗ at {_theta(g['at'])}", style="bold red")
    if x["status"] == "certified":
        return Text(f"✓ {g['points']}", style="green")
    return Text(f"{g['points']} pts", style="dim")


def _conditions_cell(x: dict[str, Any]) -> str:
    return f"{x['conditions']} {x['n_lmis']}" if x.get("n_lmis") else x["conditions"]


def summary_table(tests: Sequence[dict[str, Any]]) -> Table:
    """One row per test: name, conditions (and LMI count), status, γ_min or margin, grid.

    Parameters
    ----------
    tests
        The ``tests`` of a check report.

    Returns
    -------
    rich.table.Table
        The summary table.
    """
    t = borderless_table("test", "conditions", "status", "result", "grid")
    for x in tests:
        t.add_row(
            _name_cell(x["name"]),
            _conditions_cell(x),
            Text(x["status"].replace("_", " "), style=STATUS_STYLE.get(x["status"], "")),
            _result_cell(x),
            _grid_cell(x),
        )
    return t


def _l2_test(report: dict[str, Any]) -> dict[str, Any] | None:
    from lpvtool.lmi.families import BRL

    tests = report.get("tests", [])
    for x in tests:
        if x["name"] == BRL.test_name:
            return x
    return next((x for x in tests if x.get("proof") and x.get("gamma_min") is not None), None)


def _no_common_q(report: dict[str, Any]) -> bool:
    """Whether a closed-loop test found that no common Q exists on the grid (issue 19)."""
    return any(
        (x.get("refinement") or {}).get("common_q_on_grid") is False
        for x in report.get("tests", [])
        if x.get("role") == "closed_loop"
    )


def verdict_line(report: dict[str, Any]) -> Text:
    """The last line of ``check``: the verdict and the numbers the user came for.

    ``verdict: V · γ G certified | impossible | not excluded · γ_min M · frozen ≥ B``:
    the γ asked; whether it is certified, proven impossible (the L2 test is refuted) or
    neither (``unstable at frozen (θ)`` instead when a frozen closed loop is unstable,
    which refutes the L2 test whatever γ is); the smallest certified γ (``γ_min ≤ G``
    when the γ_min SDP stopped above the certified γ asked); and the frozen-θ H∞ lower
    bound that no certificate can beat. Each number has the digits that tell it from
    the others; it fits 80 columns.
    When γ_min was refined, the common-Q floor (a necessary condition on the grid, not a
    proof) follows it: ``γ_min A (proven) · common-Q floor F (grid)``, shortened to fit.
    When the grid proves that no common Q exists, ``no common Q on the grid`` says so
    (a refutation of the common-Q certificates, not of the closed loop).

    Parameters
    ----------
    report
        A check report.

    Returns
    -------
    rich.text.Text
        One line.
    """
    v = report["verdict"]
    line = Text("verdict: ")
    line.append(v.replace("_", " "), style=VERDICT_STYLE.get(v, ""))
    parts = []
    l2 = _l2_test(report)
    hinf = (report.get("frozen") or {}).get("hinf")
    bound = None
    if hinf:
        bound = hinf.get("lower_bound")  # proven (interval arithmetic), or None
    gmin = l2.get("gamma_min") if l2 is not None else None
    asked = l2.get("gamma") if l2 is not None else None
    # Each number gets the digits that tell it from the others on the line (issue 13:
    # γ = 0.50000001 must not print as γ_min's 0.5).
    if asked is not None and asked == gmin:
        asked = None  # no γ was asked: the test reports γ_min as its γ
    # γ is the user's number, shown exactly; the others are rounded the way that keeps
    # them true: γ_min up (every larger γ is certified too), the frozen lower bound down.
    frozen = report.get("frozen") or {}
    if l2 is not None and l2["status"] == "refuted" and frozen.get("unstable"):
        # "γ impossible" means the frozen H∞ norm exceeds γ; here a frozen closed loop
        # is unstable (possibly in a mode hidden from w and z): say that instead.
        at = frozen.get("at")
        parts.append(f"unstable at frozen ({_theta(at)})" if at else "unstable at a frozen θ")
    elif l2 is not None and asked is not None:
        state = {"certified": "certified", "refuted": "impossible"}.get(
            l2["status"], "not excluded"
        )
        parts.append(f"γ {_apart(asked, gmin, bound, exact=True)} {state}")
    if l2 is not None:
        if gmin is not None and l2["status"] == "certified" and asked is not None and asked < gmin:
            # The γ_min SDP stopped above a γ that is itself certified: the certified γ
            # bounds γ_min (the SDP's own value is in the test's line, and with -v).
            parts.append(f"γ_min ≤ {_apart(asked, gmin, bound, toward='up')}")
        elif gmin is not None:
            parts.append(f"γ_min {_apart(gmin, asked, bound, toward='up')}")
        else:
            parts.append("no γ certified")
    floor = ((l2 or {}).get("refinement") or {}).get("common_q_floor")
    if _no_common_q(report):  # the common-Q class is refuted on the grid, not the loop
        if parts and parts[-1] == "no γ certified":
            parts.pop()  # implied: no common Q proves any γ
        parts.append("no common Q on the grid")
    if bound is not None and bound > 0:
        parts.append(f"frozen ≥ {_apart(bound, asked, gmin, floor, toward='down')}")
    if not parts:
        parts.append(report["summary"])
    variants = [parts]
    if floor is not None and gmin is not None and parts and parts[-1 if bound is None else -2]:
        at = len(parts) - (0 if bound is None or not bound > 0 else 1)
        f_text = _apart(floor, gmin, asked, bound, toward="down")
        g_at = at - 1
        variants = [
            [
                *parts[:g_at],
                parts[g_at] + " (proven)",
                f"common-Q floor {f_text} (grid)",
                *parts[at:],
            ],
            [*parts[:at], f"common-Q floor {f_text}", *parts[at:]],
            [*parts[:at], f"floor {f_text}", *parts[at:]],
            [*parts[:g_at], f"{parts[g_at]}, floor {f_text}", *parts[at:]],
            parts,  # no room: the floor is in the test's row and the report
        ]
    chosen = variants[-1]
    for v in variants:  # the bracket, as long as it fits 80 columns (issue 19)
        if len(line.plain) + sum(3 + len(p) for p in v) <= 80:
            chosen = v
            break
    for p in chosen:
        line.append(" · " + p)
    return line


def _covering_line(report: dict[str, Any]) -> Text | None:
    cov = report.get("covering")
    if not cov:
        return None
    defs = ", ".join(
        f"{f['name']} = {f['expression']} ∈ [{f['min']:.6g}, {f['max']:.6g}]"
        for f in cov["fictitious_parameters"]
    )
    return Text(
        f"scheduled on ({', '.join(cov['coordinates'])}) with {defs or 'no new parameter'}; "
        f"{cov['conservative']}"
    )


def _frozen_lines(report: dict[str, Any]) -> list[Text]:
    fr = report.get("frozen")
    if not fr:
        return []
    state, style = (
        ("stable", "")
        if fr["stable"]
        else ("UNSTABLE", "bold red")
        if fr.get("unstable")
        else ("marginally stable", "yellow")
    )
    first = Text(f"frozen θ on the grid ({fr['points']} points): A_cl(θ) is ")
    first.append(state, style=style)
    worst = (
        f"worst max Re λ = {fr['max_real_part']:.4g}"
        if fr.get("spectral_radius") is None
        else f"worst spectral radius ρ = {fr['spectral_radius']:.6g} (Schur iff ρ < 1)"
    )
    first.append(f"; {worst} at ({_theta(fr['at'])})")
    lines = [first]
    h = fr.get("hinf")
    if h:
        if h.get("lower_bound"):  # proven on interval enclosures, at a θ of the declared box
            line = (
                f"frozen H∞ (z ← w) ≥ {bound_text(float(h['lower_bound']), 4, 'down')} at "
                f"({_theta(h['lower_bound_at'] or h['at'])}), proven: a lower bound on any γ"
            )
        else:
            line = (
                f"frozen H∞ (z ← w) max ≈ {h['max_norm']:.4g} at ({_theta(h['at'])}) "
                "(float64, not proven)"
            )
        for x in report["tests"]:
            if x.get("conservatism"):
                line += f"; {x['name']} γ_min / γ_frozen = {x['conservatism']:.3g}"
        lines.append(Text(line))
    return lines


def _test_details(tests: Sequence[dict[str, Any]], console: Console) -> None:
    """Each test's theorem and message, and its hypotheses as facts (yes / no, no marks)."""
    from rich.padding import Padding

    for x in tests:
        console.print()
        line = Text(x["name"], style="bold")
        line.append(f" ({x['theorem']})", style="dim")
        console.print(line)
        console.print(Padding(Text(x["message"]), (0, 0, 0, 2)))
        if x["hypotheses"]:
            facts = Table.grid(padding=(0, 2, 0, 0), pad_edge=False)
            facts.add_column(style="dim")
            facts.add_column(overflow="fold")
            for h in x["hypotheses"]:
                facts.add_row("yes" if h["holds"] else "no", Text(h["statement"]))
            console.print(Padding(facts, (0, 0, 0, 2)))


def _header(report: dict[str, Any]) -> Text:
    names = ", ".join(p["name"] for p in report.get("parameters", []))
    n = len(report.get("vertices", []))
    method = (report.get("design") or {}).get("method", "")
    time = report.get("time")
    discrete = f"; discrete time, Ts = {time['sample_time']:g} s, rates per step" if time else ""
    return Text(
        f"{report['name']} ({report['spec']}): {n} vertices over ({names}), {method} gains"
        + discrete
        + _discretisation_text(report),
        style="bold",
    )


def _discretisation_text(report: dict[str, Any]) -> str:
    """``; zoh of the continuous plant: degree …, k cells, remainder ≤ …`` (else empty)."""
    rem = report.get("remainder") or {}
    if rem.get("method") != "zoh":
        return ""
    degree = ", ".join(f"{d} in {p}" for p, d in (rem.get("degree") or {}).items())
    cells = int(rem.get("cells", 1))
    largest = max((rem.get("cell_max_entry") or {}).values(), default=0.0)
    whole = max((rem.get("max_entry") or {}).values(), default=0.0)
    on_cells = "on every cell" if cells != 1 else "on the box"
    box = f", {bound_text(float(whole), 2, 'up')} on the whole box" if cells != 1 else ""
    return (
        f"; zoh of the continuous plant, degree {degree}, {cells} cell"
        f"{'s' if cells != 1 else ''}, remainder ≤ {bound_text(float(largest), 2, 'up')} "
        f"{on_cells}{box}"
    )


def sampling_cost_table(report: dict[str, Any]) -> Table | None:
    """The discretised check beside the continuous one, per test (``sampling_cost``)."""
    cost = report.get("sampling_cost")
    if not cost:
        return None
    t = borderless_table("sampling cost", "discrete", "continuous")

    def cell(row: dict[str, Any], side: str) -> Text:
        status = str(row["status"][side])
        one = {"status": status, **{k: row[k][side] for k in ("gamma_min", "margin")}}
        result = _result_cell(one)
        text = Text(status.replace("_", " "), style=STATUS_STYLE.get(status, ""))
        return text + Text("" if result == "–" else f", {result}")

    def peak_cell(side: str) -> str:
        value, lower = peak.get(side), peak.get(f"{side}_lower_bound")
        if value is None:
            return "–"
        text = bound_text(float(value), 4, "down")
        return text + (f" (proven ≥ {bound_text(float(lower), 4, 'down')})" if lower else "")

    for row in cost["tests"]:
        t.add_row(_name_cell(row["name"]), cell(row, "discrete"), cell(row, "continuous"))
    peak = cost["frozen_peak"]
    if peak["discrete"] is not None or peak["continuous"] is not None:
        t.add_row("frozen ℓ2 / L2 peak", peak_cell("discrete"), peak_cell("continuous"))
    verdict = cost["verdict"]
    t.add_row("verdict", *(str(verdict[s]).replace("_", " ") for s in ("discrete", "continuous")))
    return t


def render_check(
    report: dict[str, Any], console: Console, *, verbose: bool = False, quiet: bool = False
) -> None:
    """The check's summary (one line per test, then the verdict line), or all its detail.

    Parameters
    ----------
    report
        A check report.
    console
        Where to print.
    verbose
        Also the design tables, the frozen-θ lines, each test's message and hypotheses.
    quiet
        Only the verdict line.
    """
    if quiet:
        console.print(verdict_line(report))
        return
    cov = _covering_line(report)
    if verbose:
        if cov is not None:
            console.print(cov)
        render_design(report, console, first=cov is None)
        _title(console, "LMI tests")
    else:
        console.print(_header(report))
    console.print(summary_table(report["tests"]))
    if verbose:
        console.print(
            Text(
                "result: γ_min is the smallest certified L2 gain, margin the verified LMI "
                "margin; grid: points of the true closed loop checked (✓ only under a "
                "certified test)",
                style="dim",
            )
        )
        for line in _frozen_lines(report):
            console.print(line)
        _test_details(report["tests"], console)
    aug = report.get("augmented")
    if aug:
        console.print(
            Text(
                f"LPV control 3 ({aug['scenario']}, eq. 35): "
                f"{str(aug['verdict']).replace('_', ' ')}, not counted"
                + (f" (ε = {aug['epsilon']:g}; {aug['summary']})" if verbose else "")
            )
        )
        if verbose and aug.get("tests"):
            console.print(summary_table(aug["tests"]))
    if report.get("actuator_limits"):
        from lpvtool.render.actuator import render_actuator

        render_actuator(report, console, verbose=verbose)
    cost = sampling_cost_table(report)
    if cost is not None:
        console.print(cost)
    elif (report.get("continuous") or {}).get("failure"):
        console.print(Text(report["continuous"]["failure"], style="dim"))
    if report.get("synthesis"):
        _render_comparison(report["synthesis"], console)
    if report.get("rate_bounded") or report.get("rate_sweep"):
        from lpvtool.render.rates import render_rates

        render_rates(report, console, verbose=verbose)
    if verbose:
        console.print(Text(report["summary"], style="dim"))
    console.print(verdict_line(report))
    hint = report.get("next_step")
    if hint:  # what to try, only when it is true (lpvtool.report.next_step)
        console.print(Text(f"next: {hint['text']}", style="dim"))
