"""Figures (PNG via matplotlib's Agg canvas; no pyplot state): geometry functions of a wheelset.

Inputs are library results in SI; axes are labelled in mm and rad.
"""

from __future__ import annotations

import os

import numpy as np

from tablegen.contact.wheelset import FLANGE_ANGLE, WheelsetFunctions
from tablegen.extras import require

_FIGURES = "drawing figures"
Figure = require("matplotlib.figure", "plot", _FIGURES).Figure
FigureCanvasAgg = require("matplotlib.backends.backend_agg", "plot", _FIGURES).FigureCanvasAgg

__all__ = [
    "binned_errors",
    "plot_check_errors",
    "plot_contact_angle_function",
    "creep_curves",
    "plot_contact_points",
    "plot_creep_curves",
    "plot_creep_saturation",
    "plot_delta_r",
    "plot_table",
    "plot_theory_comparison",
    "plot_wheelset_table",
    "theory_sweeps",
]

#: The creep models' names in figures (a table's ``creep_model``).
_MODEL_NAMES = {"fastsim": "FASTSIM", "exact": "exact theory"}


def _save(fig: Figure, path: str | os.PathLike) -> None:
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=120)


def plot_contact_angle_function(
    wf: WheelsetFunctions, path: str | os.PathLike, title: str | None = None,
    degrees: bool = False,
) -> Figure:
    """Contact angle function γ(ty) of both wheels with the contact jumps (chapter Fig. 4.17).

    γ_left and γ_right (rad, or degrees with ``degrees``) over the wheelset shift ty (mm);
    every jump of either wheel is a dotted vertical line in that wheel's colour, annotated
    with its shift; the flange contacts are dashed and the shifts beyond them (beyond the half
    play: flange contact) shaded. Returns the saved figure.
    """
    k = 180.0 / np.pi if degrees else 1.0
    fig = Figure(figsize=(8.0, 4.8))
    ax = fig.add_subplot()
    y_mm = 1e3 * wf.y
    ax.plot(y_mm, k * wf.gamma_left, color="C0", lw=1.6, label="left wheel γ_L")
    ax.plot(y_mm, k * wf.gamma_right, color="C1", lw=1.2, ls="--", label="right wheel γ_R")
    for jump in wf.jumps:
        color = "C0" if jump.side == "left" else "C1"
        ax.axvline(1e3 * jump.y, color=color, ls=":", lw=1.0, gid="jump")
        ax.annotate(f"{1e3 * jump.y:+.2f}", (1e3 * jump.y, 1.01),
                    xycoords=("data", "axes fraction"), ha="center", va="bottom", fontsize=7,
                    color=color, rotation=90)
    lo, hi = y_mm[0], y_mm[-1]
    shade = {"color": "0.88", "zorder": 0, "lw": 0, "gid": "beyond_half_play"}
    if wf.flange_left is not None:
        ax.axvline(1e3 * wf.flange_left, color="k", ls="--", lw=0.8)
        ax.axvspan(1e3 * wf.flange_left, hi, label="beyond the half play (flange contact)",
                   **shade)
    if wf.flange_right is not None:
        ax.axvline(1e3 * wf.flange_right, color="k", ls="--", lw=0.8)
        ax.axvspan(lo, 1e3 * wf.flange_right, **shade)
    if wf.half_play is not None:
        ax.annotate(
            f"1/2 play = {1e3 * wf.half_play:.2f} mm",
            (1e3 * wf.flange_left, k * 0.5 * (FLANGE_ANGLE + 1.3)),
            xytext=(-12, 0),
            textcoords="offset points",
            ha="right",
            fontsize=9,
        )
    ax.set_xlabel("wheelset lateral shift ty (mm)")
    ax.set_ylabel("contact angle γ (°)" if degrees else "contact angle γ (rad)")
    top = max(1.5, float(np.nanmax([wf.gamma_left.max(), wf.gamma_right.max()])))
    ax.set_ylim(0.0, k * top)
    ax.set_xlim(lo, hi)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper center", fontsize=9)
    if title:
        ax.set_title(title, fontsize=10, pad=30)
    fig.tight_layout()
    _save(fig, path)
    return fig


def plot_delta_r(wf: WheelsetFunctions, path: str | os.PathLike, title: str | None = None) -> None:
    """Rolling radius difference Δr(ty) (mm) and roll φ(ty) (mrad) of the wheelset."""
    fig = Figure(figsize=(8.0, 4.8))
    ax = fig.add_subplot()
    y_mm = 1e3 * wf.y
    ax.plot(y_mm, 1e3 * wf.delta_r, color="C0", lw=1.6, label="Δr = r_L − r_R")
    ax.set_xlabel("wheelset lateral shift ty (mm)")
    ax.set_ylabel("Δr (mm)")
    ax.grid(alpha=0.3)
    ax2 = ax.twinx()
    ax2.plot(y_mm, 1e3 * wf.roll, color="C2", lw=1.0, ls="--", label="roll φ")
    ax2.set_ylabel("roll φ (mrad)")
    lines = ax.get_lines() + ax2.get_lines()
    ax.legend(lines, [ln.get_label() for ln in lines], loc="upper left", fontsize=9)
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    _save(fig, path)


# ---------------------------------------------------------------------------------------------
# figures of a built table and of its accuracy check (tablegen plot / tablegen check --plot)
# ---------------------------------------------------------------------------------------------


def plot_wheelset_table(wheelset: dict[str, np.ndarray], path: str | os.PathLike,
                        title: str | None = None, half_play: float | None = None) -> Figure:
    """Δr(ty) (mm) with the equivalent cone's 2 λ ty (λ = tan γe at ŷ = 3 mm), and the
    EN 15302 equivalent conicity over the amplitude (mm), from a table's ``wheelset/`` group
    (`lookup.Table.wheelset`). With ``half_play`` (m) the conicity is drawn only up to the
    flange contact (beyond it the wheelset runs on its flanges). Returns the saved figure."""
    fig = Figure(figsize=(10.0, 4.2))
    ax, bx = fig.subplots(1, 2)
    y = 1e3 * wheelset["y"]
    ax.plot(y, 1e3 * wheelset["delta_r"], color="C0", lw=1.4, label="Δr")
    amp, con = 1e3 * wheelset["amplitude"], wheelset["conicity"]
    if amp.size and amp[0] <= 3.0 <= amp[-1]:
        lam = float(np.interp(3.0, amp, con))
        reach = 3.0 if half_play is None else 1e3 * half_play
        yy = np.array([-reach, reach])
        ax.plot(yy, 2.0 * lam * yy, color="0.3", ls="--", lw=1.0, gid="equivalent_cone",
                label=f"equivalent cone 2 λ ty, λ = tan γe(3 mm) = {lam:.3f}")
    ax.set_xlabel("wheelset lateral shift ty (mm)")
    ax.set_ylabel("rolling radius difference Δr = r_L − r_R (mm)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)
    keep = np.ones(amp.size, dtype=bool) if half_play is None else amp <= 1e3 * half_play
    bx.plot(amp[keep], con[keep], "o-", color="C3", ms=3, lw=1.2, gid="conicity")
    if half_play is not None:
        bx.axvline(1e3 * half_play, color="k", ls="--", lw=0.8)
        bx.annotate("flange contact (1/2 play)", (1e3 * half_play, 0.03),
                    xycoords=("data", "axes fraction"), xytext=(-4, 0),
                    textcoords="offset points", ha="right", fontsize=8)
    bx.axvline(3.0, color="0.4", ls=":", lw=1.0)
    bx.annotate("ŷ = 3 mm (EN 15302 reference)", (3.0, 0.97), xycoords=("data", "axes fraction"),
                xytext=(4, 0), textcoords="offset points", fontsize=8, va="top")
    if not amp.size:  # a table whose ty range is narrower than the smallest amplitude
        bx.text(0.5, 0.5, "no amplitude within the table's ty range", ha="center",
                transform=bx.transAxes, fontsize=9)
    bx.set_xlabel("amplitude of the wheelset motion ŷ (mm)")
    bx.set_ylabel("equivalent conicity tan γe (-)")
    bx.set_ylim(bottom=0.0)
    bx.grid(alpha=0.3)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    _save(fig, path)
    return fig


def plot_contact_points(wheel, rail, geometry: dict[str, np.ndarray], ty: np.ndarray,
                        path: str | os.PathLike, title: str | None = None) -> None:
    """Contact points drawn on the wheel and the rail profile, coloured by the shift ty.

    ``wheel``, ``rail``: `tablegen.profiles.Profile` (own frames, m); ``geometry``: the
    per-slot fields of `lookup.Table.geometry` at the poses ``ty`` (m; shape (nty, nslot)).
    The wheel is drawn as radius increase r − r0 with the axis inverted (flange down, as the
    wheel sits on the rail); the rail is uninclined, in its own frame (gauge side y < 0).
    """
    from matplotlib import cm, colors

    fig = Figure(figsize=(10.0, 7.0))
    aw, ar = fig.subplots(2, 1)
    norm = colors.Normalize(1e3 * float(ty.min()), 1e3 * float(ty.max()))
    cmap = cm.viridis
    yw = np.linspace(wheel.y_min, wheel.y_max, 800)
    aw.plot(1e3 * yw, 1e3 * wheel.z(yw), color="0.3", lw=1.2, label=f"wheel {wheel.name}")
    yr = np.linspace(rail.y_min, rail.y_max, 800)
    ar.plot(1e3 * yr, 1e3 * rail.z(yr), color="0.3", lw=1.2, label=f"rail {rail.name}")
    valid = geometry["valid"]
    for k in range(ty.size):
        for s in np.flatnonzero(valid[k]):
            c = cmap(norm(1e3 * ty[k]))
            y_w, y_r = geometry["y_wheel"][k, s], geometry["y_rail"][k, s]
            mk = "o" if geometry["gap"][k, s] == 0.0 else "x"
            aw.plot(1e3 * y_w, 1e3 * wheel.z(y_w), mk, color=c, ms=4)
            ar.plot(1e3 * y_r, 1e3 * rail.z(y_r), mk, color=c, ms=4)
    aw.invert_yaxis()
    aw.set_xlabel("wheel profile lateral coordinate y_w (mm, taping line 0, flange < 0)")
    aw.set_ylabel("radius increase r − r0 (mm)")
    ar.set_xlabel("rail profile lateral coordinate y_r (mm, head centre 0, gauge side < 0)")
    ar.set_ylabel("rail height z (mm, crown 0)")
    for a in (aw, ar):
        a.set_aspect("equal", adjustable="datalim")
        a.grid(alpha=0.3)
        a.legend(loc="lower right" if a is ar else "upper right", fontsize=8,
                 title="o lowest contact, x other candidate", title_fontsize=8)
    sm = cm.ScalarMappable(norm=norm, cmap=cmap)
    fig.colorbar(sm, ax=[aw, ar], label="wheelset lateral shift ty (mm)", shrink=0.8)
    if title:
        fig.suptitle(title, fontsize=10)
    _save(fig, path)


def plot_creep_saturation(table, path: str | os.PathLike, reference: dict | None = None) -> None:
    """Creep force saturation from a table's creep table: −Fx/(μN) over the reduced longitudinal
    creepage ux = ξ a/(L1 μ p0), (a) for several reduced spins at a/b = 1, (b) for several
    ellipse ratios at reduced spin 1; Kalker's linear limit dashed. ``reference`` (optional,
    ``{"xi_per_ux": float, "label": str}``) converts ux to ξ for a named contact in the title.
    """
    fig = Figure(figsize=(10.5, 4.4))
    ax, bx = fig.subplots(1, 2, sharey=True)
    ux = np.linspace(0.0, 4.0, 161)
    zero = np.zeros_like(ux)
    for uphi in (0.0, 0.5, 1.0, 2.0, 4.0):
        f = table.creep(np.ones_like(ux), ux, zero, np.full_like(ux, uphi))
        ax.plot(ux, -f.fx, lw=1.4, label=f"uφ = {uphi:g}")
    lab = np.exp(table.log_ab)
    for ab in (0.2, 0.5, 1.0, 2.0, 5.0):
        if not lab[0] <= ab <= lab[-1]:
            continue
        f = table.creep(np.full_like(ux, ab), ux, zero, np.ones_like(ux))
        bx.plot(ux, -f.fx, lw=1.4, label=f"a/b = {ab:g}")
    for a, t in ((ax, "(a) a/b = 1, uy = 0"), (bx, "(b) uφ = 1, uy = 0")):
        a.plot(ux, np.minimum(4.0 / np.pi * ux, 1.2), "k--", lw=0.8, label="linear (Kalker)")
        a.axhline(1.0, color="0.5", lw=0.8, ls=":")
        a.set_xlabel("reduced longitudinal creepage ux = ξ a / (L1 μ p0) (-)")
        a.set_title(t, fontsize=9)
        a.set_ylim(0.0, 1.1)
        a.grid(alpha=0.3)
        a.legend(fontsize=8, loc="lower right")
    ax.set_ylabel("longitudinal creep force −Fx / (μ N) (-)")
    head = (f"{_MODEL_NAMES[table.creep_model]} creep table (uφ = φ a b / (L3 μ p0))")
    if reference:
        head += f"; {reference['label']}: ux = 1 ⇔ ξ = {1e3 * reference['xi_per_ux']:.3g} ‰"
    fig.suptitle(head, fontsize=10)
    fig.tight_layout()
    _save(fig, path)


def creep_curves(table, model, N: float = 80e3, mu: float = 0.3, n: int = 41) -> dict | None:
    """Creep curves of the table's centred tread contact (load ``N`` in N, friction ``mu``)
    through the table and through the direct creep model of ``model``
    (`tablegen.check.DirectModel`: the table's own model, FASTSIM with its scheme, bound and
    discretisation or the exact theory with its grid): four sweeps from no slip to saturation,
    pure xi (-), pure eta (-), pure phi (1/m) and phi again for Mz. Returns
    ``{"contact": {...}, "model": name, "sweeps": {name: (x, table (n, 3), direct (n, 3))}}``
    with Fx, Fy (N), Mz (N m) columns, or None where the table has no contact at the centred
    pose."""
    from lookup.similarity import hertz_reduced_creepages

    centred = _centred_contact(table, N)
    if centred is None:
        return None
    a, b, cij = centred
    x = np.linspace(0.0, 1.0, n)
    zero = np.zeros(n)
    sweeps = {"Fx(xi)": (10e-3 * x, zero, zero), "Fy(eta)": (zero, 10e-3 * x, zero),
              "Fy(phi)": (zero, zero, 3.0 * x)}
    out = {}
    for name, (xi, eta, phi) in sweeps.items():
        u = np.array([hertz_reduced_creepages(a, b, N, mu, table.G, *cij, p, q, r)
                      for p, q, r in zip(xi, eta, phi, strict=True)])
        f = table.creep(np.full(n, a / b), u[:, 0], u[:, 1], u[:, 2], outside="clamp")
        scale = mu * N
        tab = np.column_stack([f.fx * scale, f.fy * scale, f.mz * scale * np.sqrt(a * b)])
        d = model.creep.forces(a, b, xi, eta, phi, N, mu, table.G, *cij)
        out[name] = ({"Fx(xi)": xi, "Fy(eta)": eta}.get(name, phi), tab, np.column_stack(d))
    return {"contact": {"a": a, "b": b, "N": N, "mu": mu, "c": cij}, "model": model.creep.name,
            "sweeps": out}


def plot_creep_curves(curves: dict, path: str | os.PathLike, title: str | None = None) -> Figure:
    """Creep curves as engineers read them (`creep_curves`): −Fx over ξ (‰), −Fy over η (‰),
    −Fy and Mz over the spin φ (1/m); the table as lines, the direct path of its creep model as
    markers, μN dotted. Returns the saved figure."""
    c = curves["contact"]
    muN = c["mu"] * c["N"]
    fig = Figure(figsize=(12.0, 3.9))
    axs = fig.subplots(1, 4)
    panels = (("Fx(xi)", 0, 1e3, "longitudinal creepage ξ (‰)", "−Fx (kN)", -1e-3),
              ("Fy(eta)", 1, 1e3, "lateral creepage η (‰)", "−Fy (kN)", -1e-3),
              ("Fy(phi)", 1, 1.0, "spin φ (1/m)", "−Fy (kN)", -1e-3),
              ("Fy(phi)", 2, 1.0, "spin φ (1/m)", "Mz (N m)", 1.0))
    for ax, (name, col, kx, xl, yl, ky) in zip(axs, panels, strict=True):
        x, tab, direct = curves["sweeps"][name]
        ax.plot(kx * x, ky * tab[:, col], color="C0", lw=1.5, label="table (lookup)",
                gid="table")
        ax.plot(kx * x, ky * direct[:, col], "o", color="C3", ms=3, mfc="none",
                label=f"direct {_MODEL_NAMES[curves.get('model', 'fastsim')]}", gid="direct")
        if col < 2:
            ax.axhline(1e-3 * muN, color="0.5", ls=":", lw=0.8)
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.grid(alpha=0.3)
    axs[0].legend(fontsize=8, loc="lower right")
    head = (f"centred tread contact: N = {1e-3 * c['N']:.0f} kN, μ = {c['mu']:g}, "
            f"a = {1e3 * c['a']:.2f} mm, b = {1e3 * c['b']:.2f} mm (μN dotted)")
    fig.suptitle(f"{title}\n{head}" if title else head, fontsize=10)
    fig.tight_layout()
    _save(fig, path)
    return fig


def theory_sweeps(contact_csv: str | os.PathLike, n: int = 21) -> dict:
    """The sweeps of CONTACT's circular-contact file (``../shared/reference-data/
    contact_creep/circular_contact_creep_curves.csv``: a = b = 6.23 mm, N = 80 kN, mu = 0.3,
    G = 82.03 GPa, nu = 0.28) through Kalker's exact theory (`tablegen.mechanics.exact`) and
    FASTSIM with the parabolic and the elliptic traction bound, on ``n`` creepages each, and
    CONTACT's own exact points. Returns ``{sweep: {"x", "exact", "parabolic", "elliptic",
    "contact_x", "contact"}}`` with (n, 3) arrays of Fx, Fy (N), Mz (N m)."""
    from tablegen.mechanics.exact import CONTACT_CASE, contact_rows, exact
    from tablegen.mechanics.fastsim import fastsim
    from tablegen.mechanics.kalker import creep_coefficients

    recs = contact_rows(str(contact_csv))
    ex = {k: np.array([r[k] for r in recs]) for k in recs[0]}
    a = float(ex["a"][0])
    N, mu, nu = CONTACT_CASE["N"], CONTACT_CASE["mu"], CONTACT_CASE["nu"]
    G = CONTACT_CASE["E"] / (2.0 * (1.0 + nu))
    c = creep_coefficients(np.array([1.0]), nu)
    cij = (float(c.c11[0]), float(c.c22[0]), float(c.c23[0]))
    sweeps = {"Fx(xi)": ("xi", 5e-3, (1.0, 0.0, 0.0), 0.0),
              "Fy(eta)": ("eta", 5e-3, (0.0, 1.0, 0.0), 0.0),
              "Fy(phi)": ("phi", 2.0, (0.0, 0.0, 1.0), 0.0),
              "Fy(phi), eta = 1e-3": ("phi", 2.0, (0.0, 0.0, 1.0), 1e-3)}
    out = {}
    for name, (var, top, (kx, ky, kp), eta0) in sweeps.items():
        x = np.linspace(0.0, top, n)
        xi, eta, phi = kx * x, ky * x + eta0, kp * x
        res = {"x": x, "exact": np.array([exact(a, a, *q, N, mu, G, nu) for q in
                                          zip(xi, eta, phi, strict=True)])}
        for bound in ("parabolic", "elliptic"):
            res[bound] = np.column_stack(fastsim(a, a, xi, eta, phi, N, mu, G, *cij,
                                                 bound=bound))
        others = [v for v in ("xi", "eta", "phi") if v != var]
        pick = np.ones(ex["a"].size, dtype=bool)
        for v in others:
            pick &= np.isclose(ex[v], eta0 if v == "eta" else 0.0, atol=1e-12)
        pick &= ex[var] >= (0.0 if eta0 == 0.0 else -1.0)
        if eta0 == 0.0:
            pick &= (ex[var] > 0.0) | ((ex["xi"] == 0) & (ex["eta"] == 0) & (ex["phi"] == 0))
        order = np.argsort(ex[var][pick])
        res["contact_x"] = ex[var][pick][order]
        res["contact"] = np.column_stack([ex[k][pick][order] for k in ("Fx", "Fy", "Mz")])
        out[name] = res
    return out


def plot_theory_comparison(sweeps: dict, path: str | os.PathLike) -> Figure:
    """FASTSIM (parabolic and elliptic bound) against Kalker's exact theory and CONTACT's
    points (`theory_sweeps`): −Fx(ξ), −Fy(η), −Fy(φ) with and without η, and Mz(φ).
    Returns the saved figure."""
    fig = Figure(figsize=(13.0, 7.0))
    axs = fig.subplots(2, 3).ravel()
    panels = (("Fx(xi)", 0, 1e3, "ξ (‰)", "−Fx (kN)", -1e-3),
              ("Fy(eta)", 1, 1e3, "η (‰)", "−Fy (kN)", -1e-3),
              ("Fy(phi)", 1, 1.0, "φ (1/m), ξ = η = 0", "−Fy (kN)", -1e-3),
              ("Fy(phi), eta = 1e-3", 1, 1.0, "φ (1/m), η = 1 ‰", "−Fy (kN)", -1e-3),
              ("Fy(phi)", 2, 1.0, "φ (1/m), ξ = η = 0", "Mz (N m)", 1.0),
              ("Fy(phi), eta = 1e-3", 2, 1.0, "φ (1/m), η = 1 ‰", "Mz (N m)", 1.0))
    styles = {"exact": ("k", "-", "exact theory (this project)"),
              "parabolic": ("C0", "--", "FASTSIM, parabolic bound (default)"),
              "elliptic": ("C1", ":", "FASTSIM, elliptic bound")}
    for ax, (name, col, kx, xl, yl, ky) in zip(axs, panels, strict=True):
        sw = sweeps[name]
        for key, (color, ls, label) in styles.items():
            ax.plot(kx * sw["x"], ky * sw[key][:, col], color=color, ls=ls, lw=1.4,
                    label=label, gid=key)
        ax.plot(kx * sw["contact_x"], ky * sw["contact"][:, col], "o", color="C3", ms=4,
                mfc="none", label="CONTACT 25.2, exact", gid="contact")
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.grid(alpha=0.3)
    axs[0].legend(fontsize=8, loc="lower right")
    fig.suptitle("Creep forces of a circular contact (a = b = 6.23 mm, N = 80 kN, μ = 0.3, "
                 "ν = 0.28): FASTSIM against Kalker's exact theory", fontsize=10)
    fig.tight_layout()
    _save(fig, path)
    return fig


def binned_errors(x, y, err, x_edges, y_edges) -> dict[str, np.ndarray]:
    """Max and p99 of ``err`` over the cells of ``x_edges`` × ``y_edges`` (samples outside
    the edges go to the border cells): {"max", "p99", "n"}, arrays of shape
    (len(y_edges) - 1, len(x_edges) - 1), NaN where a cell holds no finite sample."""
    x, y, e = (np.asarray(v, dtype=float).ravel() for v in (x, y, err))
    nx, ny = len(x_edges) - 1, len(y_edges) - 1
    ix = np.clip(np.searchsorted(x_edges, x, side="right") - 1, 0, nx - 1)
    iy = np.clip(np.searchsorted(y_edges, y, side="right") - 1, 0, ny - 1)
    out = {"max": np.full((ny, nx), np.nan), "p99": np.full((ny, nx), np.nan),
           "n": np.zeros((ny, nx), dtype=int)}
    ok = np.isfinite(e)
    cell = iy * nx + ix
    for c in np.unique(cell[ok]):
        v = e[ok & (cell == c)]
        j, i = divmod(int(c), nx)
        out["max"][j, i], out["p99"][j, i] = v.max(), np.percentile(v, 99)
        out["n"][j, i] = v.size
    return out


def _cells(n: int, ratio: float) -> tuple[int, int]:
    """(nx, ny) bins for ``n`` samples: about 40 samples a cell, nx ≈ ratio ny."""
    cells = int(np.clip(n // 40, 4, 400))
    ny = max(2, int(round(np.sqrt(cells / ratio))))
    return max(2, int(round(cells / ny))), ny


def _edges(values, k: int) -> np.ndarray:
    v = np.asarray(values, dtype=float)
    lo, hi = (float(v.min()), float(v.max())) if v.size else (0.0, 1.0)
    return np.linspace(lo, hi if hi > lo else lo + 1e-9, k + 1)


def _target(result: dict, key: str) -> float:
    """The target (fraction) the check compared ``key`` with: the result's own, else TARGETS."""
    from tablegen.check.report import TARGETS

    return float(result.get("targets", {}).get(key, {}).get("target", TARGETS[key]))


_OVER = "tab:cyan"  # outline of the cells above a target, target marks on the colour bar


def _profile_axes(bx, xlabel: str, ylabel: str, title: str, legend_size: int) -> None:
    """The error maps' side panel: log errors, labels and ticks on the right, grid, legend."""
    bx.set_yscale("log")
    _log_ticks(bx.yaxis)
    bx.set_xlabel(xlabel)
    bx.set_ylabel(ylabel)
    bx.yaxis.set_label_position("right")
    bx.yaxis.tick_right()
    bx.set_title(title, fontsize=9)
    bx.grid(alpha=0.3, which="both")
    bx.legend(fontsize=legend_size)


def _log_ticks(axis) -> None:
    """Plain numbers (0.05, 0.1, 0.2 ...) on a log axis instead of powers of ten."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    axis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_formatter(NullFormatter())


def _heat_pair(fig, axs, maps, x_edges, y_edges, k: tuple[float, float, float], unit: str,
               targets: dict, xlabel: str, ylabel: str) -> list:
    """Max and p99 heat maps (``maps`` from `binned_errors`) on one log colour scale; ``k`` the
    factors of x, y and the error to the plotted units; ``targets`` {"max"|"p99": (value in
    the plotted unit, label)}: that panel's cells above it outlined, the level marked on the
    colour bar. Returns legend handles of the targets."""
    from matplotlib.colors import LogNorm
    from matplotlib.lines import Line2D
    from matplotlib.patches import Rectangle

    kx, ky, ke = k
    vals = ke * np.concatenate([maps["max"].ravel(), maps["p99"].ravel()])
    vals = vals[np.isfinite(vals) & (vals > 0)]
    top = float(vals.max()) if vals.size else 1.0
    low = max(float(vals.min()) if vals.size else top / 10, top * 1e-4)
    for level, _ in targets.values():  # keep the targets on the colour bar
        low, top = min(low, 0.8 * level), max(top, 1.25 * level)
    norm = LogNorm(low, top)
    mesh = None
    for ax, key in zip(axs, ("max", "p99"), strict=True):
        z = ke * maps[key]
        mesh = ax.pcolormesh(kx * x_edges, ky * y_edges, np.where(z > 0, z, low), norm=norm,
                             cmap="magma_r", gid=f"heat_{key}")
        ax.set_facecolor("0.8")  # empty cells
        if key in targets:
            level = targets[key][0]
            for j, i in zip(*np.nonzero(np.nan_to_num(z) > level), strict=True):
                ax.add_patch(Rectangle((kx * x_edges[i], ky * y_edges[j]),
                                       kx * (x_edges[i + 1] - x_edges[i]),
                                       ky * (y_edges[j + 1] - y_edges[j]), fill=False,
                                       ec=_OVER, lw=1.4, gid=f"over_{key}"))
        ax.set_xlabel(xlabel)
        n = maps["n"][maps["n"] > 0]
        ax.set_title(f"{key} per cell ({n.min() if n.size else 0}–{n.max() if n.size else 0} "
                     "samples a cell; grey: none)", fontsize=9)
    axs[0].set_ylabel(ylabel)
    cb = fig.colorbar(mesh, ax=list(axs), label=unit, pad=0.01, fraction=0.04)
    _log_ticks(cb.ax.yaxis)
    handles = []
    for (level, label), ls in zip(targets.values(), ("-", "--"), strict=False):
        cb.ax.axhline(level, color=_OVER, lw=2.0, ls=ls)
        handles.append(Line2D([], [], color=_OVER, lw=2.0, ls=ls,
                              label=f"{label} (colour-bar mark; cells above it outlined)"))
    return handles


def _profile(ax, x, err, edges, kx, ke, color, label) -> None:
    """p99 (solid) and max (dotted) of ``err`` × ke per bin of ``x``, as stairs."""
    m = binned_errors(x, np.zeros(len(x)), err, edges, np.array([-1.0, 1.0]))
    for key, ls in (("p99", "-"), ("max", ":")):
        ax.stairs(ke * m[key][0], kx * edges, baseline=None, color=color, ls=ls, lw=1.4,
                  label=f"{label}, {key}", gid=f"{label}_{key}")


def plot_check_errors(result: dict, out_dir: str | os.PathLike) -> list[str]:
    """Error maps of a `tablegen.check.check_table` result (or its JSON) as binned max and p99
    heat maps: the creep-table error over (s, σ) and its profile over a/b; the pose table's
    |Δγ| over (ty, roll); the end-to-end per-contact error over (ty, roll) and its profile over
    ty. Contacts found in one path only are marked apart (not in the heat maps); the cells above
    the check's targets are outlined. A JSON of an older check without pose samples gets no
    pose map. Returns the written paths."""
    from pathlib import Path

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    smp = result["samples"]
    model = _MODEL_NAMES[result["direct"].get("creep_model", "fastsim")]
    paths = [_creep_map(result, smp["creep"], model, out / "check_creep_errors.png")]
    if "pose" in smp:
        paths.append(_pose_map(smp, result["table"], out / "check_pose_errors.png"))
    paths.append(_end_to_end_map(result, smp, model, out / "check_end_to_end_errors.png"))
    return paths


def _creep_map(result: dict, c: dict, model: str, path) -> str:
    fig = Figure(figsize=(15.0, 5.0), layout="constrained")
    axs = fig.subplots(1, 3, gridspec_kw={"width_ratios": [1, 1, 1.1]})
    err = np.asarray(c["error"], dtype=float)
    nx, ny = _cells(err.size, 1.0)
    xe, ye = np.linspace(0, 1, nx + 1), np.linspace(-1, 1, ny + 1)
    tmax, tp99 = 100 * _target(result, "creep_max"), 100 * _target(result, "creep_p99")
    handles = _heat_pair(
        fig, axs[:2], binned_errors(c["s"], c["sigma"], err, xe, ye), xe, ye, (1.0, 1.0, 100.0),
        "|ΔF| / (μ N) (%)",
        {"max": (tmax, f"max target {tmax:g} %"), "p99": (tp99, f"p99 target {tp99:g} %")},
        "creepage s = 1 − (c / (M + c))^(1/p) (-): 0 no slip, 1 sliding",
        "spin share σ = w / m, w = uφ k(a/b) (-)")
    bx = axs[2]
    ab = np.asarray(c["a_over_b"], dtype=float)
    _profile(bx, ab, err, np.geomspace(ab.min(), ab.max() * (1 + 1e-9), 13), 1.0, 100.0, "C0",
             "creep table")
    bx.set_xscale("log")
    for v, color, what in ((tmax, "C3", "max"), (tp99, "C1", "p99")):
        bx.axhline(v, color=color, ls="--", lw=1.0, label=f"{what} target {v:g} %")
    _profile_axes(bx, "ellipse ratio a/b (-)", "|ΔF| / (μ N) (%)", "per a/b bin, all creepages",
                  8)
    fig.legend(handles=handles, loc="outside lower left", ncol=2, fontsize=8, frameon=False,
               title="m = |ux| + |uy| + |uφ| (reduced creepages), c the table's creep scale",
               title_fontsize=8, alignment="left")
    fig.suptitle(f"{result['table']}: creep table vs direct {model}, {err.size} random samples",
                 fontsize=10)
    _save(fig, path)
    return str(path)


def _one_path(ax, lone: dict, kx: float, ky: float) -> list:
    """Mark the poses with a contact in one path only: × direct only, + table only."""
    ty, roll = np.asarray(lone["ty"], dtype=float), np.asarray(lone["roll"], dtype=float)
    handles = []
    for key, mk, color, label in (("direct", "x", "tab:blue", "found by the direct search only"),
                                  ("table", "+", "tab:green", "in the table only")):
        k = np.asarray(lone.get(key, []), dtype=int) > 0
        if k.any():
            handles += ax.plot(kx * ty[k], ky * roll[k], mk, color=color, ms=7, mew=1.6,
                               ls="none", gid=f"one_path_{key}",
                               label=f"pose with a contact {label} ({int(k.sum())} poses)")
    return handles


def _pose_map(smp: dict, name: str, path) -> str:
    p, q = smp["pose"], smp.get("pose_near_jumps", {"ty": [], "roll": [], "gamma_error": []})
    ty = np.concatenate([p["ty"], q["ty"]])
    roll = np.concatenate([p["roll"], q["roll"]])
    err = np.concatenate([p["gamma_error"], q["gamma_error"]])
    lone = {k: np.concatenate([p["one_path"][k], q.get("one_path", {}).get(k, [])])
            for k in ("ty", "roll", "direct", "table")}
    nx, ny = _cells(err.size, 2.5)
    xe = _edges(np.concatenate([ty, lone["ty"]]), nx)
    ye = _edges(np.concatenate([roll, lone["roll"]]), ny)
    fig = Figure(figsize=(13.0, 5.4), layout="constrained")
    axs = fig.subplots(1, 2, sharey=True)
    _heat_pair(fig, axs, binned_errors(ty, roll, err, xe, ye), xe, ye, (1e3, 1e3, 1e3),
               "contact angle error |Δγ| (mrad)", {}, "wheelset lateral shift ty (mm)",
               "wheelset roll (mrad)")
    handles = _one_path(axs[0], lone, 1e3, 1e3)
    _one_path(axs[1], lone, 1e3, 1e3)
    if handles:
        fig.legend(handles=handles, loc="outside lower center", ncol=2, fontsize=8,
                   frameon=False)
    fig.suptitle(f"{name}: pose table vs direct contact search, {err.size} matched contacts "
                 "(away from and near the jumps; max over yaw)", fontsize=10)
    _save(fig, path)
    return str(path)


def _end_to_end_map(result: dict, smp: dict, model: str, path) -> str:
    cols = {}
    for key in ("end_to_end", "near_jumps"):
        e = smp.get(key, {"ty": [], "roll": [], "error": []})
        err = np.asarray(e["error"], dtype=float)
        cols[key] = (np.asarray(e["ty"], dtype=float), np.asarray(e["roll"], dtype=float), err,
                     np.asarray(e.get("matched", [True] * err.size), dtype=bool))
    ty, roll, err, matched = (np.concatenate(v) for v in zip(*cols.values(), strict=True))
    t99 = 100 * _target(result, "end_to_end_p99")
    fig = Figure(figsize=(15.0, 5.4), layout="constrained")
    axs = fig.subplots(1, 3, gridspec_kw={"width_ratios": [1, 1, 1.1]})
    fig.suptitle(f"{result['table']}: end-to-end error, table vs direct search + Hertz + {model},"
                 f" {err.size} contacts (max over yaw, load, friction, creepages)", fontsize=10)
    if not matched.any():
        for ax in axs:
            ax.text(0.5, 0.5, "no end-to-end samples", ha="center", transform=ax.transAxes)
        _save(fig, path)
        return str(path)
    nx, ny = _cells(int(matched.sum()), 2.5)
    xe, ye = _edges(ty, nx), _edges(roll, ny)
    axs[1].sharey(axs[0])
    handles = _heat_pair(fig, axs[:2], binned_errors(ty[matched], roll[matched], err[matched],
                                                     xe, ye),
                         xe, ye, (1e3, 1e3, 100.0), "per-contact error |ΔF| / (μ Nₖ) (%)",
                         {"p99": (t99, f"p99 target {t99:g} % (away from jumps)")},
                         "wheelset lateral shift ty (mm)", "wheelset roll (mrad)")
    lone = ~matched
    for ax in axs[:2]:
        if lone.any():
            h = ax.plot(1e3 * ty[lone], 1e3 * roll[lone], "x", color="tab:blue", ms=7, mew=1.6,
                        ls="none", gid="one_path",
                        label=(f"loaded contact in one path only ({int(lone.sum())}; its error "
                               "is its whole force: not in the maps)"))
    handles += h if lone.any() else []
    bx = axs[2]
    te = _edges(ty, int(np.clip(matched.sum() // 60, 4, 24)))
    for key, color, label in (("end_to_end", "C0", "away from jumps"),
                              ("near_jumps", "C3", "near jumps")):
        t, _, e, m = cols[key]
        if m.any():
            _profile(bx, t[m], e[m], te, 1e3, 100.0, color, label)
    bx.axhline(t99, color="k", ls="--", lw=1.0, label=f"p99 target {t99:g} % (away)")
    _profile_axes(bx, "wheelset lateral shift ty (mm)", "per-contact error |ΔF| / (μ Nₖ) (%)",
                  "per ty bin, contacts in both paths", 7)
    fig.legend(handles=handles, loc="outside lower left", ncol=2, fontsize=8, frameon=False)
    _save(fig, path)
    return str(path)


JUMP_WINDOWS = ((0.0e-3, 0.6e-3), (4.7e-3, 5.3e-3), (5.95e-3, 6.55e-3))
"""ty windows (m) of `jump_sweep`: around the S1002/UIC60 tread jumps (0.23 mm, the second
tread contact folding away at 0.48 mm) and the two-point and flange contacts (4.99, 6.26 mm)."""


def jump_sweep(table, model, windows=JUMP_WINDOWS, step: float = 0.01e-3, N: float = 60e3,
               mu: float = 0.3, eta: float = 1e-3) -> list[dict]:
    """Quasi-static sweeps of the left wheel over ty (m) at roll = yaw = 0 through the table and
    through the direct path of ``model`` (`tablegen.check.DirectModel`): load ``N`` (N),
    friction ``mu``, lateral creepage ``eta`` (-) at every contact. Per window a dict: ``ty``
    (n,); ``table`` and ``direct``, each with per-pose ``Fy_track`` (N, the wheel's lateral
    force in the track frame, `lookup.physics.track_forces`) and per-contact lists of
    (ty, N_k (N), y_wheel (m)) points."""
    from lookup.physics import track_forces
    from tablegen.check.sections import direct_forces

    lo, hi = (float(v) for v in table.ty_range)
    out = []
    for a, b in windows:
        a, b = max(a, lo), min(b, hi)
        if b <= a:
            continue
        ty = np.arange(a, b + 0.5 * step, step)
        res = table.forces(ty, 0.0, 0.0, 0.0, eta, 0.0, mu, N=N, outside="clamp")
        geo = table.geometry(ty, 0.0, 0.0, outside="clamp")
        on = res["valid"] & (res["N"] > 0)
        tab = {"Fy_track": res["Fy_track"],
               "points": [(t, n, y) for i, t in enumerate(ty)
                          for n, y in zip(res["N"][i][on[i]], geo["y_wheel"][i][on[i]],
                                          strict=True)]}
        fy, pts = np.full(ty.size, np.nan), []
        for i, t in enumerate(ty):
            try:
                d = direct_forces(model, float(t), 0.0, 0.0, N, 0.0, eta, 0.0, mu)
            except ValueError:
                continue
            fy[i] = sum(track_forces(f, n, g, False)[0]
                        for f, n, g in zip(d.Fy, d.N, d.gamma, strict=True))
            pts += [(t, n, y) for n, y in zip(d.N, d.y_wheel, strict=True)]
        out.append({"ty": ty, "table": tab, "direct": {"Fy_track": fy, "points": pts}})
    return out


def plot_jump_sweep(sweeps: list[dict], path: str | os.PathLike, title: str | None = None
                    ) -> Figure:
    """`jump_sweep` as three rows over ty (mm), one column per window: the contacts' normal
    loads N_k (kN), the wheel's lateral force Fy_track (kN), the contacts' positions on the
    wheel profile (mm); the table as dots, the direct path as rings. Returns the figure."""
    fig = Figure(figsize=(4.0 * len(sweeps), 8.5))
    axs = np.asarray(fig.subplots(3, len(sweeps), squeeze=False))
    for j, sw in enumerate(sweeps):
        ty = 1e3 * sw["ty"]
        for key, style in (("table", dict(marker=".", ls="none", color="C0", ms=3)),
                           ("direct", dict(marker="o", ls="none", color="C3", ms=4,
                                           mfc="none", mew=0.7))):
            pts = np.array(sw[key]["points"]).reshape(-1, 3)
            label = "table (lookup)" if key == "table" else "direct path"
            axs[0, j].plot(1e3 * pts[:, 0], 1e-3 * pts[:, 1], label=label, gid=key, **style)
            axs[1, j].plot(ty, 1e-3 * sw[key]["Fy_track"], gid=key, **style)
            axs[2, j].plot(1e3 * pts[:, 0], 1e3 * pts[:, 2], gid=key, **style)
        for i, yl in enumerate(("contact loads N_k (kN)", "wheel lateral force (kN)",
                                "contact on the wheel y_w (mm)")):
            axs[i, j].grid(alpha=0.3)
            if j == 0:
                axs[i, j].set_ylabel(yl)
        axs[2, j].set_xlabel("lateral shift ty (mm)")
    axs[0, 0].legend(fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    _save(fig, path)
    return fig


def plot_table(table, out_dir: str | os.PathLike) -> list[str]:
    """All figures of a table into ``out_dir``: contact angle function with the jumps
    (Fig. 4.17, from the table's profiles and placement), Δr and conicity (the table's
    wheelset group), contact points on the profiles, creep saturation, creep curves of the
    centred tread contact against the direct creep model, quasi-static sweeps through the contact
    jumps against the direct path. Returns the paths."""
    from pathlib import Path

    from tablegen.check import direct_model
    from tablegen.contact.wheelset import wheelset_functions

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    model = direct_model(table)
    name = f"{model.wheel.name} on {model.rail.name}"
    pl = model.placement
    desc = (f"{name}, 1:{1 / pl.inclination:.0f}, gauge {1e3 * pl.gauge:.0f} mm, "
            f"flange back {1e3 * pl.flange_back:.0f} mm" if pl.inclination > 0 else name)
    paths = []
    half = max(abs(float(v)) for v in table.ty_range)
    wf = wheelset_functions(model.wheel, model.rail, np.linspace(-half, half, 481),
                            placement=pl, include_jumps=True)
    p = out / "contact_angle.png"
    plot_contact_angle_function(wf, p, title=f"contact angle function, {desc}")
    paths.append(str(p))
    ws = table.wheelset()
    if ws:
        p = out / "delta_r_conicity.png"
        plot_wheelset_table(ws, p, title=f"rolling radius difference and conicity, {desc}",
                            half_play=wf.half_play)
        paths.append(str(p))
    ty = np.linspace(*table.ty_range, 61)
    geo = table.geometry(ty, 0.0, 0.0, outside="clamp")
    p = out / "contact_points.png"
    plot_contact_points(model.wheel, model.rail, geo, ty, p,
                        title=f"contact points at roll = yaw = 0, {desc}")
    paths.append(str(p))
    p = out / "creep_saturation.png"
    plot_creep_saturation(table, p, reference=_reference_contact(table))
    paths.append(str(p))
    curves = creep_curves(table, model)
    if curves is not None:
        p = out / "creep_curves.png"
        plot_creep_curves(curves, p, title=f"creep curves, {desc}")
        paths.append(str(p))
    sweeps = jump_sweep(table, model)
    if sweeps:
        p = out / "contact_jumps.png"
        plot_jump_sweep(sweeps, p, title=f"quasi-static sweeps through the contact jumps, "
                        f"roll = yaw = 0, N = 60 kN, η = 1e-3, μ = 0.3; {desc}")
        paths.append(str(p))
    return paths


def _centred_contact(table, N: float) -> tuple[float, float, tuple[float, ...]] | None:
    """(a, b (m), (c11, c22, c23)) of the table's tread contact at the centred pose under the
    load N (N), or None if the table has none there."""
    ty0 = float(np.clip(0.0, *table.ty_range))
    g = table.geometry(ty0, 0.0, 0.0, outside="clamp")
    ok = np.flatnonzero(g["valid"] & (g["gap"] == 0.0))
    if ok.size == 0:
        return None
    k = int(ok[0])
    return (float(g["a1"][k] * np.cbrt(N)), float(g["b1"][k] * np.cbrt(N)),
            tuple(float(g[c][k]) for c in ("c11", "c22", "c23")))


def _reference_contact(table, N: float = 80e3, mu: float = 0.3) -> dict | None:
    """ξ per unit reduced creepage of the centred tread contact (N, mu), or None."""
    from lookup.similarity import flexibilities

    centred = _centred_contact(table, N)
    if centred is None:
        return None
    a, b, cij = centred
    p0 = 1.5 * N / (np.pi * a * b)
    L1, _, _ = flexibilities(a, b, table.G, *cij)
    return {"xi_per_ux": float(L1 * mu * p0 / a),
            "label": f"centred tread contact, N = {N / 1e3:.0f} kN, μ = {mu:g}"}
