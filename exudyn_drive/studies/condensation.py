"""The Fig. 8 study: error (39) of the condensed model against the number m of master modes."""
from __future__ import annotations

import io
from pathlib import Path
from typing import Callable

from ..analysis.condensation import error_39
from ..api import simulate
from ..drive.model import DriveModel
from ..errors import DriveInputError
from ..files import save_figure_atomic, write_atomic
from .mapplot import pyplot

DEFAULT_MODES = (20, 30, 40, 50, 60, 70, 80, 90, 100, 120, 140, 160, 180, 187)


def condensation_errors(model: DriveModel, modes=DEFAULT_MODES, horizons=(0.05, 0.1, 0.2),
                        output_step: float = 1e-4, progress: Callable[[str], None] | None = None) -> list[dict]:
    """Rows {m, T, delta_paper, delta_peak} for the linear mesh (as the paper's Fig. 8).

    Full and condensed models on the matrix engine's exact propagator, output every ``output_step`` [s];
    the error (39) compares the 187 coordinates q of both.
    """
    for T in horizons:
        if not T >= output_step:
            raise DriveInputError(f"horizons: T = {T:g} s, shorter than the output interval {output_step:g} s; "
                                  "expected at least one interval (the error (39) compares samples after t = 0)")
    t_end = max(horizons)
    full = simulate(model, "matrix", "linear", t_end=t_end, output_step=output_step)
    rows = []
    for k, m in enumerate(modes):
        q_m = simulate(model, "matrix", "linear", t_end=t_end, output_step=output_step, modes=m).q
        for T in horizons:
            sel = full.t <= T + 1e-12
            err = error_39(full.q[:, sel], q_m[:, sel])
            rows.append({"m": m, "T": T, "delta_paper": err["paper"], "delta_peak": err["peak"]})
        if progress:
            progress(f"  [{k + 1}/{len(modes)}] m = {m}: Delta(T = {t_end:g} s) = {rows[-1]['delta_peak']:.3e} (peak form)")
    return rows


def smallest_adequate_m(rows: list[dict], T: float, accuracy: float, key: str = "delta_peak") -> int | None:
    """The smallest m whose error stays below ``accuracy`` for it and every larger m tried."""
    ms = sorted({r["m"] for r in rows if r["T"] == T})
    err = {r["m"]: r[key] for r in rows if r["T"] == T}
    for m in ms:
        if all(err[mm] <= accuracy for mm in ms if mm >= m):
            return m
    return None


def condensation_study(model: DriveModel, out: Path, modes=None, horizons=(0.05, 0.1, 0.2), accuracy: float = 0.01,
                       progress: Callable[[str], None] | None = None) -> list[Path]:
    """Write condensation.csv, condensation.png and condensation.md (the Fig. 8 study)."""
    plt = pyplot()
    modes = tuple(modes or DEFAULT_MODES)
    horizons = tuple(sorted(horizons))
    if progress:
        progress(f"Fig. 8 study: full model and {len(modes)} condensed models, linear mesh, T = {horizons} s")
    rows = condensation_errors(model, modes, horizons, progress=progress)
    buf = io.StringIO()
    buf.write("m [-],T [s],delta_paper [-],delta_peak [-]\n")
    for r in rows:
        buf.write(f"{r['m']},{r['T']:g},{r['delta_paper']:.6e},{r['delta_peak']:.6e}\n")
    paths = [write_atomic(out / "condensation.csv", buf.getvalue())]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharex=True)
    for ax, key, title in ((axes[0], "delta_peak", "eq. (39), |q_i| replaced by its peak"),
                           (axes[1], "delta_paper", "eq. (39) as printed (|q_i| > 1e-3 peak)")):
        for T in horizons:
            ms = [r["m"] for r in rows if r["T"] == T]
            ax.semilogy(ms, [max(r[key], 1e-16) for r in rows if r["T"] == T], "o-", label=f"T = {T:g} s")
        ax.axvline(80, color="k", ls="--", lw=0.8, label="paper: m = 80")
        ax.axhline(accuracy, color="tab:red", ls=":", lw=0.8, label=f"accuracy {accuracy:g}")
        ax.set(xlabel="number of master modes m [-]", ylabel="average relative error Delta_{m,J} [-]", title=title)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    fig.suptitle(f"Fig. 8: error of the condensed model, linear mesh ({model.params.meta.name} data, "
                 f"s0 = {model.s0:g}, v = {model.speed * 3.6:g} km/h)")
    fig.tight_layout()
    paths.append(save_figure_atomic(fig, out / "condensation.png"))
    plt.close(fig)
    lines = ["# Fig. 8 study: error (39) of the condensed model", "",
             f"Data: {model.params.meta.name}; s0 = {model.s0:g}, v = {model.speed * 3.6:g} km/h; linear mesh; "
             f"exact propagator at 10 kHz output.", "",
             "| m | " + " | ".join(f"Delta peak, T = {T:g} s | Delta paper, T = {T:g} s" for T in horizons) + " |",
             "|---|" + "---|---|" * len(horizons)]
    for m in modes:
        cells = []
        for T in horizons:
            r = next(r for r in rows if r["m"] == m and r["T"] == T)
            cells += [f"{r['delta_peak']:.2e}", f"{r['delta_paper']:.2e}"]
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    lines += ["", f"Smallest m with Delta below {accuracy:g} for it and every larger m (peak form):"]
    for T in horizons:
        lines.append(f"- T = {T:g} s: m = {smallest_adequate_m(rows, T, accuracy)}")
    r80 = [r for r in rows if r["m"] == 80]
    if r80:
        lines += ["", "The paper calls m = 80 suitable; here at m = 80: " +
                  ", ".join(f"Delta(T = {r['T']:g} s) = {r['delta_peak']:.2e} (peak), {r['delta_paper']:.2e} (printed)"
                            for r in r80) + "."]
    paths.append(write_atomic(out / "condensation.md", "\n".join(lines) + "\n"))
    return paths
