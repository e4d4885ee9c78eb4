"""F(I, J) against the backward integration time, one PNG per speed, as the thesis's Figs. 4 and 5."""

from __future__ import annotations

import math
from pathlib import Path

from controller_fmu.design.linear_model import linear_model
from controller_fmu.design.riccati import C_NOMINAL, riccati_history, settle_time, steady_gains
from controller_fmu.gain_table import F_ROW_UNITS, T_FINAL, Variant
from fmu_common.errors import ProjectError
from plant_fmu.vehicle import Vehicle

PLOT_SPEEDS_FTPS = (5.07, 25.35)  # thesis Figs. 4.1-4.8 and 5.1-5.8


def plot_histories(vehicle: Vehicle, variant: Variant | str, out_dir: str | Path, *,
                   speeds_ftps=PLOT_SPEEDS_FTPS, w1: float = 1.0, w2: float = 3000.0,
                   c1: float = C_NOMINAL, c2: float = C_NOMINAL, t_final: float = T_FINAL) -> list[Path]:
    """One PNG per speed, eight panels F(I, J) versus tau = t_f - t, as the thesis's Figs. 4 and 5."""
    import matplotlib  # here, not at import: the table does not need it
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    variant = Variant.parse(variant)
    out_dir = Path(out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ProjectError(f"{out_dir}: cannot create the plot folder: {exc}") from None
    paths = []
    for u in speeds_ftps:
        g, b = linear_model(vehicle, u, variant)
        f_ss = steady_gains(g, b, w1, w2, c1, c2)
        hist = riccati_history(g, b, w1, w2, c1, c2, t_final)
        ts = settle_time(hist.tau, hist.f, f_ss)
        fig, axes = plt.subplots(4, 2, figsize=(10, 11), sharex=True)
        for i in range(4):
            for j in range(2):
                ax = axes[i, j]
                ax.plot(hist.tau, hist.f[:, i, j], color="black", lw=1.2)
                ax.axhline(f_ss[i, j], color="tab:blue", ls="--", lw=0.8)
                if math.isfinite(ts):
                    ax.axvline(ts, color="tab:red", ls=":", lw=0.8)
                ax.set_title(f"F({i + 1},{j + 1}) vs time   [{F_ROW_UNITS[i]}]", fontsize=10)
                ax.grid(True, alpha=0.3)
                if i == 3:
                    ax.set_xlabel("integration time tau = t_f - t (s)")
        settle_txt = f"{ts:.1f} s" if math.isfinite(ts) else f"not within {t_final:g} s"
        fig.suptitle(f"UA = {u:.2f} FT/SEC   {vehicle.name}, {variant.value} model, w1 = {w1:g}, w2 = {w2:g}, "
                     f"c1 = {c1:g}, c2 = {c2:g}\ndashed: steady state (ARE); dotted: 1 % settle time "
                     f"{settle_txt}", fontsize=10)
        fig.tight_layout(rect=(0, 0, 1, 0.95))
        path = out_dir / f"gains_{vehicle.name}_{variant.value}_u{u:.2f}.png"
        try:
            fig.savefig(path, dpi=90)
        except OSError as exc:
            raise ProjectError(f"{path}: cannot write the plot: {exc}") from None
        finally:
            plt.close(fig)
        paths.append(path)
    return paths
