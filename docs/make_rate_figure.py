"""Regenerate the rate-dependence table and figure of docs/simulation.md ("Rate dependence").

Drives the insertion rig (groove layout 2, to its second groove) at 5, 1, 0.2 and 0.05 mm/s for
stiffness levels 3, 7, B and F, once with the scenes' friction (``snapfit_physics.IMPRATIO``) and
once with ``IMPRATIO_RATE_INDEPENDENT``; writes ``docs/img/sim_rate_dependence.png`` and prints the
Markdown table. The slowest runs take about a minute each (about 12 min in all). Usage::

    python docs/make_rate_figure.py > /tmp/rate.md
"""
from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from poempel_cad.config import Config  # noqa: E402
from poempel_sim import insertion_rig as ir  # noqa: E402
from poempel_sim import snapfit_physics as sp  # noqa: E402

IMG = Path(__file__).resolve().parent / "img"
LEVELS = (3, 7, 11, 15)
SPEEDS_M_S = (5e-3, 1e-3, 0.2e-3, 0.05e-3)
IMPRATIOS = (sp.IMPRATIO, sp.IMPRATIO_RATE_INDEPENDENT)


def main() -> None:
    IMG.mkdir(parents=True, exist_ok=True)
    ratio = {}  # (impratio, level) -> peak / W at each speed
    rows = []
    n, total = 0, len(IMPRATIOS) * len(LEVELS) * len(SPEEDS_M_S)
    for imp in IMPRATIOS:
        for level in LEVELS:
            cfg = Config(stiffness_level=level, groove_layout=2, target_groove=1)
            r_level = []
            for v in SPEEDS_M_S:
                res = ir.analyse_insertion(ir.run_insertion(cfg, speed_m_s=v, impratio=imp))
                peak = float(np.mean(res.peak_n))
                r_level.append(peak / res.analytic_peak_n)
                rows.append((imp, level, v, res.analytic_peak_n, peak))
                n += 1
                print(f"[{n}/{total}] impratio {imp:g}, level {level:X}, {v * 1e3:g} mm/s: {peak:.2f} N",
                      file=sys.stderr, flush=True)
            ratio[(imp, level)] = r_level
    fig, ax = plt.subplots(figsize=(7, 4.2))
    colors = ("tab:blue", "tab:orange", "tab:green", "tab:red")
    for imp, style in zip(IMPRATIOS, ("--", "-")):
        for level, color in zip(LEVELS, colors):
            ax.plot(np.array(SPEEDS_M_S) * 1e3, ratio[(imp, level)], style, marker="o", color=color,
                    label=f"level {level:X}, impratio {imp:g}")
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_xscale("log")
    ax.set_xlabel("insertion speed of the stiff drive [mm/s]")
    ax.set_ylabel("mean edge peak / analytic W")
    ax.set_title("Snap-fit peak force against insertion speed (insertion rig)")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(IMG / "sim_rate_dependence.png", dpi=120)
    print("| impratio | level | analytic W [N] | " + " | ".join(f"{v * 1e3:g} mm/s [N]" for v in SPEEDS_M_S) + " |")
    print("|---|---|---|" + "---|" * len(SPEEDS_M_S))
    for imp in IMPRATIOS:
        for level in LEVELS:
            got = [r for r in rows if r[0] == imp and r[1] == level]
            print(f"| {imp:g} | {level:X} | {got[0][3]:.2f} | "
                  + " | ".join(f"{p:.2f} ({p / w:.0%})" for _, _, _, w, p in got) + " |")


if __name__ == "__main__":
    main()
