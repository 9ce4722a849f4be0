#!/usr/bin/env python3
"""Regenerate the data of the seed paper's Figs. 3-10 (Müller, Krenkel &
Pöschel, PRE 85, 041306, 2012) with the edgas CLI, as CSV + SVG in one folder.

Usage: tools/paper_figures.py [OUTPUT_FOLDER]   (default out/paper-figures)
The binary is $EDGAS or target/release/edgas (build it with
`cargo build --release`). Standard library only.

Writes, per figure panel, the sweep CSV(s) of `edgas sweep`, an SVG drawn
here, and `zero_crossings.csv`: the eccentricity where ε_n^HS changes sign
(refined by root finding in `edgas sweep`) next to the paper's estimate
(Eq. 20 with Eq. 23 or Eq. 27, bracket corrected).
"""

import csv
import json
import math
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EDGAS = os.environ.get("EDGAS", os.path.join(ROOT, "target", "release", "edgas"))
OUT = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "out", "paper-figures")
GRID = "0:0.999:200"

# Fig. 4 parameters (linear dashpot) and Fig. 8 parameters (viscoelastic).
DASHPOT = {"model": "linear-dashpot", "stiffness": 1.5e5, "damping": 1000, "radius": 0.1, "density": 1140}
HERTZ = {"model": "viscoelastic", "material": "soft-silicon-rubber", "dissipation": 1e-4, "radius": 0.1}
SPEED = 10.0

crossings = []


def flags(params):
    out = []
    for key, value in params.items():
        out += ["--" + key.replace("_", "-"), str(value)]
    return out


def sweep(name, params, speeds=(SPEED,), figure="", label="", grid=GRID):
    """Run `edgas sweep`; return the CSV rows (as dicts of floats)."""
    path = os.path.join(OUT, name + ".csv")
    cmd = [EDGAS, "sweep"] + flags(params) + ["--eccentricities", grid,
                                              "--speeds", ",".join(str(s) for s in speeds),
                                              "-o", path, "--json"]
    result = subprocess.run(cmd, capture_output=True, text=True)
    if result.returncode != 0:
        sys.exit("edgas failed: " + " ".join(cmd) + "\n" + result.stderr)
    summary = json.loads(result.stdout)
    for c in summary["zero_crossings"]:
        crossings.append({
            "figure": figure, "curve": label or name, "speed": c["speed"],
            "zero_crossing": c["eccentricity"], "eq20_estimate": c["eq20_estimate"],
        })
    with open(path) as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def nice_ticks(lo, hi, target=6):
    """Round tick values inside [lo, hi], about `target` of them: the
    multiples of a step 1, 2, 2.5 or 5 × 10^k (the rule of the binary's
    plots, src/report/ticks.rs: the count nearest `target`; on a tie 1, 2
    or 5 before 2.5, then the larger step; no 2.5 × 10^k where the labels
    would need four digits)."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return []
    lo, hi = min(lo, hi), max(lo, hi)
    if hi == lo:
        return [lo]
    k = math.floor(math.log10((hi - lo) / (max(target, 2) - 1)))
    magnitude = max(abs(lo), abs(hi))
    best = None
    for e in (k - 1, k, k + 1):
        for m, exp in ((1, e), (2, e), (25, e - 1), (5, e)):
            step = float(f"{m}e{exp}")
            if m == 25 and magnitude >= 40 * step * (1 - 1e-9):
                continue
            first = math.ceil(lo / step - 1e-9)
            last = math.floor(hi / step + 1e-9)
            count = last - first + 1
            if not 1 <= count <= 10000:
                continue
            key = (abs(count - target), m == 25)
            if best is None or key <= best[0]:
                best = (key, m, exp, first, last)
    if best is None:
        return [lo, hi]
    _, m, exp, first, last = best
    return [float(f"{i * m}e{exp}") + 0.0 for i in range(first, last + 1)]


def tick_label(value, step):
    """The shortest decimal naming `value` to within a millionth of `step`
    ("0.6", not "0.6000000000000001"); scientific outside 1e-3 .. 1e5."""
    tol = step * 1e-6
    if abs(value) <= tol:
        return "0"
    scientific = not 1e-3 <= abs(value) <= 1e5
    for digits in range(17):
        s = f"{value:.{digits}e}" if scientific else f"{value:.{digits}f}"
        if abs(float(s) - value) <= tol:
            break
    if scientific:
        mantissa, exponent = s.split("e")
        s = f"{mantissa}e{int(exponent)}"
    return s


def axis_ticks(lo, hi, target):
    """[(value, label)] of at least 3 round ticks inside [lo, hi]."""
    for t in range(target, target + 5):
        ticks = nice_ticks(lo, hi, t)
        if len(ticks) >= 3:
            break
    step = min((b - a for a, b in zip(ticks, ticks[1:])), default=1.0)
    return [(v, tick_label(v, step)) for v in ticks]


def svg_plot(name, title, xlabel, ylabel, curves, markers=(), ylim=None, xlim=None):
    """A minimal line plot with round labelled ticks on both axes (x and y
    labels with their units). curves: [(label, xs, ys, dashed)];
    markers: [(x, y, shape)]."""
    w, h, left, right, top, bottom = 720, 480, 70, 170, 40, 50
    xs_all = [x for _, xs, _, _ in curves for x in xs]
    ys_all = [y for _, _, ys, _ in curves for y in ys if math.isfinite(y)]
    x0, x1 = xlim if xlim else (min(xs_all), max(xs_all))
    y0, y1 = ylim if ylim else (min(ys_all), max(ys_all))
    if y1 == y0:
        y1 = y0 + 1
    if not ylim:  # pad by 5 %, as the ticks then fall inside
        y0, y1 = y0 - 0.05 * (y1 - y0), y1 + 0.05 * (y1 - y0)
    px = lambda x: left + (x - x0) / (x1 - x0) * (w - left - right)
    py = lambda y: h - bottom - (y - y0) / (y1 - y0) * (h - top - bottom)
    colors = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2"]
    s = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">',
         f'<rect width="{w}" height="{h}" fill="white"/>',
         f'<text x="{w / 2}" y="20" text-anchor="middle" font-size="14">{title}</text>']
    for v, label in axis_ticks(x0, x1, 6):
        x = px(v)
        s.append(f'<line x1="{x:.1f}" x2="{x:.1f}" y1="{top}" y2="{h - bottom}" stroke="#e6e6e6"/>')
        s.append(f'<line x1="{x:.1f}" x2="{x:.1f}" y1="{h - bottom}" y2="{h - bottom + 5}" stroke="black"/>')
        s.append(f'<text x="{x:.1f}" y="{h - bottom + 18}" text-anchor="middle">{label}</text>')
    for v, label in axis_ticks(y0, y1, 6):
        y = py(v)
        s.append(f'<line x1="{left}" x2="{w - right}" y1="{y:.1f}" y2="{y:.1f}" stroke="#e6e6e6"/>')
        s.append(f'<line x1="{left - 5}" x2="{left}" y1="{y:.1f}" y2="{y:.1f}" stroke="black"/>')
        s.append(f'<text x="{left - 8}" y="{y + 4:.1f}" text-anchor="end">{label}</text>')
    s.append(f'<rect x="{left}" y="{top}" width="{w - left - right}" height="{h - top - bottom}" fill="none" stroke="black"/>')
    if y0 < 0 < y1:
        s.append(f'<line x1="{left}" x2="{w - right}" y1="{py(0):.1f}" y2="{py(0):.1f}" stroke="#999"/>')
    s.append(f'<text x="{(left + w - right) / 2}" y="{h - 12}" text-anchor="middle">{xlabel}</text>')
    s.append(f'<text x="16" y="{h / 2}" text-anchor="middle" transform="rotate(-90 16 {h / 2})">{ylabel}</text>')
    for i, (label, xs, ys, dashed) in enumerate(curves):
        c = colors[i % len(colors)] if not dashed else colors[(i // 2) % len(colors)]
        pts = " ".join(f"{px(x):.1f},{py(min(max(y, y0), y1)):.1f}" for x, y in zip(xs, ys) if math.isfinite(y))
        dash = ' stroke-dasharray="6,4"' if dashed else ""
        s.append(f'<polyline fill="none" stroke="{c}" stroke-width="1.5"{dash} points="{pts}"/>')
        ly = top + 14 + 16 * i
        s.append(f'<line x1="{w - right + 8}" x2="{w - right + 30}" y1="{ly - 4}" y2="{ly - 4}" stroke="{c}"{dash}/>')
        s.append(f'<text x="{w - right + 34}" y="{ly}">{label}</text>')
    for x, y, shape in markers:
        if shape == "o":
            s.append(f'<circle cx="{px(x):.1f}" cy="{py(y):.1f}" r="4" fill="black"/>')
        else:
            s.append(f'<text x="{px(x):.1f}" y="{py(y) + 4:.1f}" text-anchor="middle" font-size="14">×</text>')
    s.append("</svg>")
    with open(os.path.join(OUT, name + ".svg"), "w") as f:
        f.write("\n".join(s))


E_LABEL = "eccentricity e = d/l (dimensionless)"
E_LIM = (0.0, 1.0)
EPS_LABEL = "ε_n^HS (dimensionless)"


def eps_figure(name, title, runs, figure, grid=GRID, unit=""):
    """runs: [(label, params, speed)] → ε_n^HS(e) curves with zero crossings (●) and Eq. 20 (×);
    the legend gives each label with `unit`."""
    curves, markers = [], []
    for label, params, speed in runs:
        rows = sweep(f"{name}_{label}".replace(" ", "").replace("=", "").replace("/", ""), params, (speed,),
                     figure, label, grid)
        legend = f"{label} {unit}" if unit else label
        curves.append((legend, [r["eccentricity"] for r in rows], [r["eps_n_hs"] for r in rows], False))
        c = crossings[-1]
        if c["zero_crossing"] is not None:
            markers.append((c["zero_crossing"], 0.0, "o"))
        if c["eq20_estimate"] is not None:
            markers.append((c["eq20_estimate"], 0.0, "x"))
    svg_plot(name, title + " (● zero crossing, × Eq. 20)", E_LABEL, EPS_LABEL, curves, markers, (-1.05, 1.05), E_LIM)


def with_(base, **kw):
    d = dict(base)
    d.update(kw)
    return d


def main():
    os.makedirs(OUT, exist_ok=True)
    if not os.path.exists(EDGAS):
        sys.exit(f"{EDGAS} not found: run `cargo build --release` or set EDGAS")

    # Fig. 3: Eq. 16, ε_n^HS(φ′) of elastic spheres for several e (closed form).
    phis = [i * (math.pi / 2) / 200 for i in range(201)]
    curves = []
    with open(os.path.join(OUT, "fig3.csv"), "w", newline="") as f:
        wr = csv.writer(f)
        wr.writerow(["eccentricity", "rotation", "eps_n_hs"])
        for e in [0.1, 0.3, 0.5, 0.7, 0.9, 0.99]:
            ys = [math.cos(p + math.asin(e)) / math.sqrt(1 - e * e) for p in phis]
            for p, y in zip(phis, ys):
                wr.writerow([e, p, y])
            curves.append((f"e = {e}", phis, ys, False))
    svg_plot("fig3", "Fig. 3: elastic spheres, Eq. 16", "rotation φ′ (rad)", EPS_LABEL, curves, (), (-3, 1.05))

    # Fig. 4: linear dashpot, τ(e), φ′(e), ε_n^HS and ε_n (dissipative and elastic).
    damped = sweep("fig4_damped", DASHPOT, figure="4", label="γ = 1000 kg/s")
    elastic = sweep("fig4_elastic", with_(DASHPOT, damping=0), figure="4", label="γ = 0")
    es = [r["eccentricity"] for r in damped]
    svg_plot("fig4a", "Fig. 4(a): contact time", E_LABEL, "contact time τ (s)",
             [("γ = 1000 kg/s", es, [r["contact_time"] for r in damped], False),
              ("γ = 0", es, [r["contact_time"] for r in elastic], False)], xlim=E_LIM)
    svg_plot("fig4b", "Fig. 4(b): rotation of the normal", E_LABEL, "rotation φ′ (rad)",
             [("γ = 1000 kg/s", es, [r["rotation"] for r in damped], False),
              ("γ = 0", es, [r["rotation"] for r in elastic], False)], xlim=E_LIM)
    svg_plot("fig4c", "Fig. 4(c): ε_n^HS (solid), ε_n (dashed)", E_LABEL, "ε_n^HS, ε_n (dimensionless)",
             [("ε_n^HS γ=1000 kg/s", es, [r["eps_n_hs"] for r in damped], False),
              ("ε_n γ=1000 kg/s", es, [r["eps_n"] for r in damped], True),
              ("ε_n^HS γ=0", es, [r["eps_n_hs"] for r in elastic], False),
              ("ε_n γ=0", es, [r["eps_n"] for r in elastic], True)], (), (-1.05, 1.05), E_LIM)

    # Fig. 5: (a) damping γ (kg/s); (b) stiffness k (kN/m), elastic.
    eps_figure("fig5a", "Fig. 5(a): linear dashpot, damping γ",
               [(f"γ={g}", with_(DASHPOT, damping=g), SPEED) for g in [0, 250, 500, 1000, 2000]], "5a",
               unit="kg/s")
    eps_figure("fig5b", "Fig. 5(b): elastic linear dashpot, stiffness k",
               [(f"k={k // 1000}kN/m", with_(DASHPOT, damping=0, stiffness=k), SPEED)
                for k in [50000, 100000, 150000, 300000, 1000000]], "5b")
    # Fig. 6: (a) speed, (b) radius, (c) density; same parameters as Fig. 4.
    eps_figure("fig6a", "Fig. 6(a): linear dashpot, impact speed",
               [(f"v={v}", DASHPOT, v) for v in [1, 5, 10, 20, 30]], "6a", unit="m/s")
    eps_figure("fig6b", "Fig. 6(b): linear dashpot, radius",
               [(f"R={r}", with_(DASHPOT, radius=r), SPEED) for r in [0.05, 0.1, 0.2, 0.4]], "6b", unit="m")
    eps_figure("fig6c", "Fig. 6(c): linear dashpot, density",
               [(f"rho={d}", with_(DASHPOT, density=d), SPEED) for d in [500, 1140, 2000, 5000]], "6c", unit="kg/m³")
    # Fig. 7: elastic Hertz, the materials of Table I.
    materials = ["iron", "copper", "magnesium", "nylon", "hard-silicon-rubber", "soft-silicon-rubber"]
    eps_figure("fig7", "Fig. 7: elastic Hertz, Table I materials",
               [(m, with_(HERTZ, material=m, dissipation=0), SPEED) for m in materials], "7",
               grid="0:0.99999:1000")  # metals cross above e = 0.999
    # Fig. 8: soft silicon rubber: (a) speed (elastic), (b) radius, (c) A.
    eps_figure("fig8a", "Fig. 8(a): elastic soft rubber, impact speed",
               [(f"v={v}", with_(HERTZ, dissipation=0), v) for v in [1, 5, 10, 20]], "8a", unit="m/s")
    eps_figure("fig8b", "Fig. 8(b): soft rubber A=1e-4 s, radius",
               [(f"R={r}", with_(HERTZ, radius=r), SPEED) for r in [0.01, 0.05, 0.1, 0.2]], "8b", unit="m")
    eps_figure("fig8c", "Fig. 8(c): soft rubber, dissipative constant A",
               [(f"A={a}", with_(HERTZ, dissipation=a), SPEED) for a in [0, 1e-4, 5e-4, 1e-3]], "8c", unit="s")
    # Fig. 9: elastic soft rubber: (a) Poisson ratio, (b) density, (c) Young's modulus.
    eps_figure("fig9a", "Fig. 9(a): elastic Hertz, Poisson ratio",
               [(f"nu={nu}", with_(HERTZ, dissipation=0, poisson=nu), SPEED) for nu in [-0.9, -0.5, 0.0, 0.3, 0.5]], "9a")
    eps_figure("fig9b", "Fig. 9(b): elastic Hertz, density",
               [(f"rho={d}", with_(HERTZ, dissipation=0, density=d), SPEED) for d in [1000, 2000, 4000, 8000]], "9b",
               unit="kg/m³")
    eps_figure("fig9c", "Fig. 9(c): elastic Hertz, Young's modulus",
               [(f"Y={y:g}", with_(HERTZ, dissipation=0, young=y), SPEED) for y in [5e6, 1e7, 5e7, 1e8]], "9c", unit="Pa")
    # Fig. 10: elastic smooth vs frictional (k_t = 1e5 N/m, μ = 1e8, the paper's cap Eq. 31).
    fric = {"friction_stiffness": 1e5, "friction_coefficient": 1e8, "friction_cap": "paper"}
    for panel, base in [("a", with_(DASHPOT, damping=0)), ("b", with_(HERTZ, dissipation=0))]:
        smooth = sweep(f"fig10{panel}_smooth", base, figure="10" + panel, label="smooth")
        rough = sweep(f"fig10{panel}_friction", with_(base, **fric), figure="10" + panel, label="friction")
        es = [r["eccentricity"] for r in smooth]
        svg_plot(f"fig10{panel}", f"Fig. 10({panel}): smooth (solid) vs frictional (dashed)",
                 E_LABEL, EPS_LABEL,
                 [("smooth", es, [r["eps_n_hs"] for r in smooth], False),
                  ("friction", es, [r["eps_n_hs"] for r in rough], True)], (), (-1.05, 1.05), E_LIM)

    with open(os.path.join(OUT, "zero_crossings.csv"), "w", newline="") as f:
        wr = csv.DictWriter(f, ["figure", "curve", "speed", "zero_crossing", "eq20_estimate", "difference"])
        wr.writeheader()
        for c in crossings:
            d = None
            if c["zero_crossing"] is not None and c["eq20_estimate"] is not None:
                d = c["eq20_estimate"] - c["zero_crossing"]
            wr.writerow(dict(c, difference=d))
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
