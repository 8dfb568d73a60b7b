"""Time-history figures in the style of Fig. 7 (and Figs. 10, 12)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

#: Panels available to :func:`plot_time_history`, with (label, paper-unit scale).
PANELS = {
    "force": ("excitation force F_e [mN]", "F_e", 1e3),
    "acceleration": ("inner-mass acceleration [m/s$^2$]", "A_m", 1.0),
    "displacement": ("capsule displacement X_c [mm]", "X_c", 1e3),
    "relative": ("relative displacement X_r [mm]", None, 1e3),
    "velocity": ("capsule velocity V_c [mm/s]", "V_c", 1e3),
}
DEFAULT_PANELS = ("force", "acceleration", "displacement")


def time_history_samples(result, samples_per_period: int = 400):
    """Dense output of ``result``'s window, re-simulated if it has none."""
    if result.t is not None and result.t.size:
        return result.t, result.dense
    from ..simulation import simulate

    n0, na = result.transient_periods, result.periods
    T = result.excitation.period
    t = np.linspace(n0 * T, (n0 + na) * T, na * samples_per_period + 1)
    again = simulate(result.params, result.excitation, transient_periods=n0, periods=na,
                     initial_state=result.initial_state, method=result.method, t_eval=t,
                     record_events=False)
    return again.t, again.dense


def draw_panels(axes, result, panels, periods_shown=5, samples_per_period=400) -> None:
    """Draw the time-history ``panels`` of the last ``periods_shown`` periods on ``axes``.

    Shared by :func:`plot_time_history` and the figures of :mod:`.dynamics`. Values are in
    the paper's units (mN, mm); the capsule displacement starts at zero.
    """
    t, dense = time_history_samples(result, samples_per_period)
    T = result.excitation.period
    keep = t >= t[-1] - periods_shown * T - 1e-12
    t_plot = t[keep] - t[keep][0]
    for ax, name in zip(axes, panels, strict=True):
        label, key, scale = PANELS[name]
        if key is None:
            y = dense["X_m"][keep] - dense["X_c"][keep]
        elif key == "X_c":
            y = dense["X_c"][keep] - dense["X_c"][keep][0]
        else:
            y = dense[key][keep]
        ax.plot(t_plot, y * scale, color="tab:red", lw=1.0)
        ax.set_ylabel(label, fontsize=8)
        ax.grid(alpha=0.3)
        if name == "relative":
            for level in (result.params.G_2, -result.params.G_3):
                ax.axhline(level * 1e3, color="tab:blue", lw=0.8, ls="--")
    axes[-1].set_xlabel("time [s]")


def plot_time_history(result, path=None, *, panels=DEFAULT_PANELS, periods_shown=5,
                      samples_per_period=400):
    """Excitation, inner-mass acceleration and capsule displacement against time.

    Parameters
    ----------
    result : SimulationResult
    path : str or Path, optional
        Where to save the figure (PNG by suffix); the figure is returned either way.
    panels : sequence of str
        Keys of :data:`PANELS`, top to bottom.
    periods_shown : int
        How many of the last periods of the window to draw.
    """
    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    unknown = [p for p in panels if p not in PANELS]
    if unknown:
        from ..errors import ParameterError

        raise ParameterError(
            f"unknown panel(s) {', '.join(unknown)}; valid panels are {', '.join(PANELS)}"
        )
    fig, axes = plt.subplots(len(panels), 1, sharex=True, figsize=(7, 2.2 * len(panels)))
    axes = np.atleast_1d(axes)
    draw_panels(axes, result, panels, periods_shown, samples_per_period)
    e = result.excitation
    axes[0].set_title(
        f"f = {e.f:g} Hz, P_d = {e.P_d * 1e3:.1f} mN, D = {e.D:g} ({result.method}); "
        f"V_avg = {result.average_velocity * 1e3:.3f} mm/s",
        fontsize=9,
    )
    fig.tight_layout()
    if path is not None:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig
