"""Reports of a prescribed-stroke TEC vehicle run: summary, figures and netCDF datasets.

Everything here reads a :class:`~wingbeat.studies.tec_vehicle.TECRun`; nothing here
calls a solver. Display units, the thesis's: mm for the linkage and the free play, deg
for angles, gf for thrust and every force, mN·mm for moments, Hz, mW.
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from wingbeat.aero.peters import DEFAULT_INFLOW_STATES
from wingbeat.quantities import quantity
from wingbeat.reports import style
from wingbeat.studies.tec_vehicle import (
    G0,
    PITCH_B,
    ROLL_B,
    YAW_B,
    SteadyCycle,
    TECRun,
)

__all__ = [
    "datasets",
    "figures",
    "flexible_label",
    "frequency_key",
    "model_label",
    "summary",
    "unsteady_label",
]

GF = 1e3 / G0  # N -> gf
MN_MM = 1e6  # N m -> mN mm
AXES = {"roll": ROLL_B, "pitch": PITCH_B, "yaw": YAW_B}
AXIS_NAMES = ("x_B", "y_B", "z_B")


def model_label(r: TECRun) -> str:
    """One line naming the model that produced the run's forces and moments."""
    d = r.resolved.design
    return (f"rigid wing pitching on a root spring (calibrated), quasi-steady blade element "
            f"({d.aerodynamics.coefficients}), prescribed ±{np.degrees(d.drive.amplitude):g}° "
            "sinusoidal stroke; not the thesis's flexible beam + Peters unsteady model")  # fmt: skip


def unsteady_label(r: TECRun) -> str:
    """One line naming the model of ``[studies.unsteady_inflow]``'s cycles."""
    a = next(iter(r.unsteady_designs.values())).design.aerodynamics
    n = a.inflow_states if a.inflow_states is not None else f"{DEFAULT_INFLOW_STATES} (default)"
    return (
        f"the same rigid wing and root spring, blade element on {a.strips} strips with "
        f"Peters' finite-state inflow ({n} states per strip, docs/models.md section 38)"
    )


def flexible_label(r: TECRun, inflow: str) -> str:
    """One line naming the model of a ``[studies.flexible_wing]`` cycle (``inflow``
    ``"quasi-steady"`` or ``"peters"``)."""
    rv = next(v for (_, i), v in r.flexible_designs.items() if i == inflow)
    tw, strips = rv.design.wings.twist, rv.system.wings[0].aero.r.shape[0]
    air = (f"quasi-steady blade element on {strips} strips" if inflow == "quasi-steady"
           else f"blade element on {strips} strips with Peters' inflow")  # fmt: skip
    return (
        f"wing twisting about its leading edge ({tw.elements} torsion elements, GJ "
        f"{tw.torsional_rigidity * 1e3:.3g} mN·m²) on the same root spring, {air} "
        "(docs/models.md section 39)"
    )


def _f(x, nd=4):
    x = float(x)
    return round(x, nd) if np.isfinite(x) else None


def frequency_key(hz: float) -> str:
    """``24.0 -> "24hz"``, ``11.4 -> "11p4hz"`` (the summary's thrust keys)."""
    return f"{hz:g}".replace(".", "p") + "hz"


def _cycle_summary(c: SteadyCycle) -> dict:
    aoa = np.degrees(c.mid_stroke_angle_of_attack)
    amp = np.degrees(c.pitch_amplitude)
    return {
        "converged": bool(c.success),
        "message": c.solution.message,
        "thrust_gf": _f(c.thrust * GF, 3),
        "mid_stroke_angle_of_attack_deg_left": _f(aoa[0], 2),
        "mid_stroke_angle_of_attack_deg_right": _f(aoa[1], 2),
        "pitch_amp_deg_left": _f(amp[0], 2),
        "pitch_amp_deg_right": _f(amp[1], 2),
        "mean_stroke_power_mW": _f(c.mean_stroke_power * 1e3, 4),
        "max_floquet_multiplier": _f(c.solution.max_multiplier, 5),
    }


def summary(r: TECRun) -> dict:
    """JSON-able summary (display units; every block names the model behind it)."""
    d = r.resolved.design
    out = {"case": d.meta.name, "design": r.resolved.source, "converged": r.success,
           "model": model_label(r)}  # fmt: skip
    trials = {}
    for name, c in r.trials.items():
        trial = r.designs[name]
        block = {"label": r.labels[name], "frequency_hz": trial.design.drive.frequency,
                 "span_mm": _f(trial.design.wings.span * 1e3, 3)}  # fmt: skip
        block.update(_cycle_summary(c))
        trials[name] = block
    out["trials"] = trials
    out["thrust_gf"] = {}
    for name, t in trials.items():  # keyed by frequency; a second trial at one takes its name
        key = frequency_key(t["frequency_hz"])
        out["thrust_gf"][key if key not in out["thrust_gf"] else f"{key}_{name}"] = t["thrust_gf"]
    out["thrust_gf"]["model"] = model_label(r)
    if r.optimum is not None:
        o = r.optimum
        lk = o.linkage
        dims = {k: _f(getattr(lk, k) * 1e3, 3) for k in ("r1", "r2", "h1", "h2", "h3")}
        backlash = d.actuator.backlash
        out["tec"] = {
            **{f"{k}_mm": v for k, v in dims.items()},
            "theta1_deg": _f(np.degrees(o.theta1), 3),
            "theta2_deg": _f(np.degrees(o.theta2), 3),
            "free_play_mm_initial": _f(r.free_play_map.initial_free_play * 1e3, 3),
            "free_play_mm_optimised": _f(lk.free_play_at_root(backlash) * 1e3, 3),
            "optimiser": o.message,
            "grid_theta1_deg": _f(np.degrees(r.grid.best_theta[0]), 3),
            "grid_theta2_deg": _f(np.degrees(r.grid.best_theta[1]), 3),
            "model": "thesis eqs. (1)-(8), SLSQP on JAX gradients, |r1 - r2| < "
            f"{d.studies.tec_linkage.max_length_difference * 1e3:g} mm, arm angles ≤ "
            f"{np.degrees(d.actuator.angle_range):g}°; free play = arm × full backlash band",
        }
    if r.free_play is not None:
        fp = {}
        for twist, modes in r.free_play.cycles.items():
            key = f"twist_{np.degrees(twist):g}deg"
            fp[key] = {}
            for mode, c in modes.items():
                b = _cycle_summary(c)
                asym = c.half_wave_asymmetry
                b["half_wave_asymmetry_Fx"] = _f(asym[0], 5)
                b["half_wave_asymmetry_Fz"] = _f(asym[2], 5)
                b["root_band_deg"] = _f(np.degrees(c.root_band[1]), 4)
                if mode != "no_free_play":
                    rms, peak = r.free_play.pitch_deviation(twist, mode)
                    added = r.free_play.added_harmonics(twist, mode) * GF
                    b["pitch_deviation_rms_deg"] = _f(np.degrees(rms), 4)
                    b["pitch_deviation_max_deg"] = _f(np.degrees(peak), 4)
                    b["added_harmonics_gf_Fx"] = _f(added[0], 5)
                    b["added_harmonics_gf_Fz"] = _f(added[2], 5)
                fp[key][mode] = b
        out["free_play"] = fp
    if r.moments is not None:
        m = r.moments
        out["control_moment_mN_mm"] = {n: _f(m.moment(n)[AXES[n]] * MN_MM, 2)
                                      for n in m.cycles if n in AXES}  # fmt: skip
        out["control_moment_mN_mm"]["trial"] = m.trial
        out["control_moment_mN_mm"]["twist_deg"] = _f(np.degrees(m.twist), 3)
        out["control_moment_mN_mm"]["model"] = model_label(r)
        out["control_moment_vectors_mN_mm"] = {
            n: {a: _f(v * MN_MM, 2) for a, v in zip(AXIS_NAMES, m.moment(n), strict=True)}
            for n in m.cycles
        }
    if r.unsteady is not None:
        blocks = {}
        for name, c in r.unsteady.items():
            d = r.unsteady_designs[name].design
            blocks[name] = {"frequency_hz": d.drive.frequency, "span_mm": _f(d.wings.span * 1e3, 3),
                            **_cycle_summary(c)}  # fmt: skip
        out["unsteady_inflow"] = {"model": unsteady_label(r), "trials": blocks}
    if r.flexible is not None:
        blocks = {}
        for (name, inflow), c in r.flexible.items():
            d = r.flexible_designs[name, inflow].design
            amp = (c.outputs["tip_twist"].max(axis=0) - c.outputs["tip_twist"].min(axis=0)) / 2
            blocks.setdefault(inflow, {})[name] = {
                "frequency_hz": d.drive.frequency, "span_mm": _f(d.wings.span * 1e3, 3),
                **_cycle_summary(c), "tip_twist_amplitude_deg": _f(np.degrees(amp.mean()), 3)}  # fmt: skip
        out["flexible_wing"] = {inflow: {"model": flexible_label(r, inflow), "trials": b}
                                for inflow, b in blocks.items()}  # fmt: skip
    return out


# ----------------------------------------------------------------------------------------
# datasets
# ----------------------------------------------------------------------------------------
def _cycle_dataset(c: SteadyCycle, attrs: dict) -> xr.Dataset:
    t = c.time
    wing = ["left", "right"]
    axis = list(AXIS_NAMES)
    units = {"phi": "rad", "psi": "rad", "phi_dot": "rad/s", "psi_dot": "rad/s",
             "shaft_twist": "rad", "servo_angle": "rad", "root_moment": "N m",
             "servo_torque": "N m", "stroke_torque": "N m", "angle_of_attack": "rad",
             "root_band": "rad"}  # fmt: skip
    data = {k: (("time", "wing"), c.outputs[k], {"units": u}) for k, u in units.items()}
    data["force_B"] = (("time", "wing", "axis"), c.force_B, {"units": "N"})
    data["torque_B"] = (("time", "wing", "axis"), c.torque_B,
                        {"units": "N m", "about": "each shoulder"})  # fmt: skip
    data["moment_cm_B"] = (("time", "axis"), c.moment_cm_B,
                           {"units": "N m", "about": "centre of mass"})  # fmt: skip
    ds = xr.Dataset(data, coords={"time": ("time", t, {"units": "s"}), "wing": wing, "axis": axis})
    ds.attrs.update(attrs)
    ds.attrs.update(c.solution.status_attrs())
    ds.attrs["period_s"] = float(c.solution.period)
    ds.attrs["thrust_N"] = float(c.thrust)
    ds.attrs["shoulders_B_m"] = np.asarray(c.shoulders_B).ravel()
    return ds


def _inputs(d) -> dict:
    """The design values a cycle was computed for (SI), as netCDF attributes."""
    return {"stroke_amplitude_rad": d.drive.amplitude, "frequency_Hz": d.drive.frequency,
            "span_m": d.wings.span, "chord_m": d.wings.chord,
            "root_stiffness_N_m_per_rad": d.wings.rotation.hinge_stiffness,
            "backlash_rad": d.actuator.backlash,
            "twist_commands_rad": np.array([d.drive.twist_left, d.drive.twist_right])}  # fmt: skip


def datasets(r: TECRun) -> dict[str, xr.Dataset]:
    """``cycle_<trial>``, ``free_play_<twist>_<mode>``, ``control_moments`` and
    ``control_<input>`` (with ``control_neutral``), ``unsteady_cycle_<trial>`` (Peters
    inflow), ``tec_linkage``, ``tec_grid`` and
    ``tec_free_play_map`` (SI, ``units`` attributes; each cycle carries the design values
    it was computed for)."""
    from wingbeat import __version__

    base = {"design": r.resolved.source, "wingbeat_version": __version__, "model": model_label(r)}
    out = {}
    for name, c in r.trials.items():
        out[f"cycle_{name}"] = _cycle_dataset(
            c, {**base, "trial": name, **_inputs(r.designs[name].design)}
        )
    if r.free_play is not None:
        for twist, modes in r.free_play.cycles.items():
            for mode, c in modes.items():
                tag = f"{np.degrees(twist):g}deg".replace(".", "p").replace("-", "m")
                attrs = {**base, **_inputs(r.designs["design"].design), "mode": mode,
                         "twist_commands_rad": np.array([twist, twist]),
                         "servo_on_main_shaft": int(mode == "initial_design")}  # fmt: skip
                if mode == "no_free_play":
                    attrs["backlash_rad"] = 0.0
                out[f"free_play_{tag}_{mode}"] = _cycle_dataset(c, attrs)
    if r.moments is not None:
        m = r.moments
        names = list(m.cycles)
        ds = xr.Dataset(
            {"moment_cm_B": (("input", "axis"), np.stack([m.moment(n) for n in names]),
                             {"units": "N m", "about": "centre of mass, minus the neutral cycle"}),
             "left_multiplier": (("input",), [m.multipliers[n][0] for n in names]),
             "right_multiplier": (("input",), [m.multipliers[n][1] for n in names])},
            coords={"input": names, "axis": list(AXIS_NAMES)},
        )  # fmt: skip
        ds.attrs.update(base, trial=m.trial, twist_rad=float(m.twist))
        out["control_moments"] = ds
        d = r.designs[m.trial].design
        for n, c in [("neutral", m.neutral), *m.cycles.items()]:
            lr = (0.0, 0.0) if n == "neutral" else m.multipliers[n]
            attrs = {**base, **_inputs(d), "trial": m.trial, "input": n,
                     "twist_commands_rad": np.array(lr) * m.twist}  # fmt: skip
            out[f"control_{n}"] = _cycle_dataset(c, attrs)
    if r.unsteady is not None:
        for name, c in r.unsteady.items():
            d = r.unsteady_designs[name].design
            out[f"unsteady_cycle_{name}"] = _cycle_dataset(
                c,
                {
                    **base,
                    "model": unsteady_label(r),
                    "trial": name,
                    **_inputs(d),
                    "strips": d.aerodynamics.strips,
                    "inflow_states": d.aerodynamics.inflow_states or 8,
                },  # fmt: skip
            )
    if r.flexible is not None:
        for (name, inflow), c in r.flexible.items():
            d = r.flexible_designs[name, inflow].design
            ds = _cycle_dataset(c, {**base, "model": flexible_label(r, inflow), "trial": name,
                                    **_inputs(d), "inflow": inflow,
                                    "twist_elements": d.wings.twist.elements,
                                    "torsional_rigidity_N_m2": d.wings.twist.torsional_rigidity})  # fmt: skip
            ds["tip_twist"] = (("time", "wing"), c.outputs["tip_twist"],
                               {"units": "rad", "relative_to": "the root's pitch"})  # fmt: skip
            tag = "qs" if inflow == "quasi-steady" else inflow
            out[f"flexible_cycle_{tag}_{name}"] = ds
    if r.optimum is not None:
        out["tec_linkage"] = r.optimum.to_xarray().assign_attrs(base)
        out["tec_grid"] = r.grid.to_xarray().assign_attrs(base)
        out["tec_free_play_map"] = r.free_play_map.to_xarray().assign_attrs(base)
    return out


# ----------------------------------------------------------------------------------------
# figures
# ----------------------------------------------------------------------------------------
def figures(r: TECRun) -> dict[str, Figure]:
    """The thesis-like figures: the linkage contour (Fig. 2.8) and free-play map, thrust
    histories (Figs. 3.7, 3.11), twist with and without free play, the force spectrum,
    and the control moments (Table 3.5)."""
    figs = {"thrust_history": _fig_thrust(r)}
    if r.optimum is not None:
        from wingbeat.reports.tec_design import free_play_figure, tec_contour_figure

        figs["tec_contour"] = tec_contour_figure(r.grid, r.optimum)
        figs["free_play_map"] = free_play_figure(r.free_play_map)
    if r.free_play is not None:
        figs["twist_free_play"] = _fig_twist(r)
        figs["force_spectrum"] = _fig_spectrum(r)
    if r.moments is not None:
        figs["control_moments"] = _fig_moments(r)
    return figs


def _phase(c: SteadyCycle):
    return c.time / c.solution.period


#: the body axes as mathtext
_AXIS_TEX = {"x_B": "$x_B$", "y_B": "$y_B$", "z_B": "$z_B$"}


@style.styled
def _fig_thrust(r: TECRun):
    fig, ax = style.figure(style.TWO_COLUMN, 2.9)
    fz, thrust = quantity("vertical_force"), quantity("thrust")
    for k, (name, c) in enumerate(r.trials.items()):
        d = r.designs[name].design
        color = style.CYCLE[k % len(style.CYCLE)]
        ax.plot(_phase(c), fz.display(c.force_B[:, :, 2].sum(axis=1)), color=color,
                label=f"{name.replace('_', ' ')}: {d.wings.span * 1e3:g} mm wing at "
                f"{d.drive.frequency:g} Hz; cycle mean (dotted) "
                f"{thrust.display(c.thrust):.2f} {thrust.unit}")  # fmt: skip
        ax.axhline(thrust.display(c.thrust), color=color, ls=":", lw=1)
        u = (r.unsteady or {}).get(name)
        if u is not None:
            ax.plot(_phase(u), fz.display(u.force_B[:, :, 2].sum(axis=1)), "--", color=color,
                    label=f"{name.replace('_', ' ')}, Peters inflow: cycle mean "
                    f"{thrust.display(u.thrust):.2f} {thrust.unit}")  # fmt: skip
        f = (r.flexible or {}).get((name, "peters"))
        if f is not None:
            ax.plot(_phase(f), fz.display(f.force_B[:, :, 2].sum(axis=1)), "-.", color=color,
                    label=f"{name.replace('_', ' ')}, twisting wing + Peters: cycle mean "
                    f"{thrust.display(f.thrust):.2f} {thrust.unit}")  # fmt: skip
    ax.axhline(0, color="0.6", lw=0.6, zorder=1)
    ax.set_xlabel(quantity("cycle_phase").label)
    ax.set_ylabel(fz.label)
    style.legend_below(ax, ncols=2)
    what = (
        "quasi-steady (solid) and Peters-inflow (dashed) aerodynamics"
        if r.unsteady
        else "quasi-steady aerodynamics"
    )
    wing = "rigid wing on a root spring"
    if r.flexible:
        wing = "wing on a root spring: rigid with"
        what += "; twisting with Peters dash-dotted"
    ax.set_title(f"Vertical force over one steady cycle ({wing} {what})", loc="left")
    return fig


_MODE_STYLE = {
    "no_free_play": ("k", "--", "no free play"),
    "free_play": (style.OKABE_ITO["blue"], "-", "free play through the optimised TEC"),
    "initial_design": (style.OKABE_ITO["vermillion"], "-",
                       "free play, servo on the main shaft (initial design)"),
}  # fmt: skip


@style.styled
def _fig_twist(r: TECRun):
    cyc = r.free_play.cycles
    fig, axes = style.figure(style.TWO_COLUMN, 2.1 * len(cyc) + 0.7, len(cyc), 2, sharex=True,
                             squeeze=False)  # fmt: skip
    band = np.degrees(r.resolved.design.actuator.backlash)
    pitch, change = quantity("psi"), quantity("pitch_change")
    for row, (twist, modes) in zip(axes, cyc.items(), strict=True):
        ref = modes["no_free_play"].outputs["psi"][:, 1]
        for mode, c in modes.items():
            color, ls, label = _MODE_STYLE[mode]
            psi = c.outputs["psi"][:, 1]
            row[0].plot(_phase(c), pitch.display(psi), ls, color=color, label=label)
            if mode != "no_free_play":
                row[1].plot(_phase(c), change.display(psi - ref), ls, color=color, label=label)
        row[0].set_ylabel(pitch.label)
        row[1].set_ylabel(change.label)
        row[0].set_title(f"right wing, twist command {np.degrees(twist):g}°", loc="left")
        row[1].set_title(f"what the ±{band:g}° servo free play changes", loc="left")
        for ax in row:
            ax.axhline(0, color="0.6", lw=0.6, zorder=1)
    for ax in axes[-1]:
        ax.set_xlabel(quantity("cycle_phase").label)
    fig.legend(*axes[0, 0].get_legend_handles_labels(), loc="outside upper center", ncols=3)
    return fig


@style.styled
def _fig_spectrum(r: TECRun):
    fp = r.free_play
    cyc = fp.cycles
    fig, axes = style.figure(style.TWO_COLUMN, 2.2 * len(cyc) + 1.0, len(cyc), 2, squeeze=False)
    k = np.arange(fp.harmonics + 1)
    modes = fp.MODES
    w = 0.8 / len(modes)
    amp_q = quantity("force_harmonic")
    for row, (twist, cycles) in zip(axes, cyc.items(), strict=True):
        for j, (axis, name) in enumerate(
            ((0, "fore-aft force $F_x$"), (2, "vertical force $F_z$"))
        ):
            ax = row[j]
            for m, mode in enumerate(modes):
                color, _, label = _MODE_STYLE[mode]
                amp = amp_q.display(cycles[mode].force_spectrum(fp.harmonics)[:, axis])
                ax.bar(k + (m - (len(modes) - 1) / 2) * w, np.maximum(amp, 1e-9), w,
                       color=color, label=label)  # fmt: skip
            ax.set_yscale("log")
            ax.set_ylim(bottom=1e-4)
            ax.set_xticks(k)
            ax.set_xlabel(quantity("harmonic").label)
            ax.set_ylabel(amp_q.label)
            ax.set_title(f"{name}, both wings, twist command {np.degrees(twist):g}°", loc="left")
            ax.grid(False, axis="x")
    style.legend_below(axes[-1, 0], *axes[0, 0].get_legend_handles_labels())
    fig.suptitle("Airframe force spectrum. Mirror-symmetric flapping puts $F_x$ in odd and $F_z$ "
                 "in even harmonics; a twist command breaks that, and free play adds to the "
                 "higher harmonics")  # fmt: skip
    return fig


@style.styled
def _fig_moments(r: TECRun):
    m = r.moments
    names = list(m.cycles)
    fig, ax = style.figure(style.ONE_COLUMN, 3.0)
    q = quantity("control_moment")
    x = np.arange(len(names))
    w = 0.26
    for j, (axis, what) in enumerate(zip(AXIS_NAMES, ("roll", "pitch", "yaw"), strict=True)):
        vals = [q.display(m.moment(n)[j]) for n in names]
        ax.bar(x + (j - 1) * w, vals, w, label=f"{what} (about {_AXIS_TEX[axis]})",
               color=style.CYCLE[j])  # fmt: skip
    ax.axhline(0, color="0.4", lw=0.6)
    sign = lambda v: f"{v:+g}".replace("-", "−")  # noqa: E731
    ax.set_xticks(x, [f"{n}\n(L {sign(m.multipliers[n][0])}, R {sign(m.multipliers[n][1])})"
                      for n in names])  # fmt: skip
    ax.grid(False, axis="x")
    ax.set_xlabel("control input")
    ax.set_ylabel(q.label)
    ax.set_title(f"Cycle-mean moments about the CoM at {np.degrees(m.twist):g}° twist "
                 f"({r.labels[m.trial]}), minus the neutral cycle", loc="left")  # fmt: skip
    ax.legend(loc="upper left")
    return fig
