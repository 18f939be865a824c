"""Reports of the MFI thorax studies: summary, netCDF datasets and figures.

Everything here reads a :class:`~wingbeat.studies.mfi_thorax.MFIThoraxRun`; nothing
here computes a design. The figures follow the paper's: the two-stage transmission's
input–output curve (Fig. 3b), flexure stiffness over length (Fig. 8b), the linear
thorax's frequency responses (Figs. 10–11), the wing differential's rotation, the
trajectory and its actuator deflections (Fig. 15b) and PD force tracking (Fig. 16).
Display units from :mod:`wingbeat.quantities`: deg, µm, mm, mN·mm/rad, Hz, µN, mN, ms, %.
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.ticker import NullFormatter

from wingbeat.dynamics.mfi_thorax import INPUTS
from wingbeat.quantities import annotate, quantity
from wingbeat.reports import steady_cycle, style
from wingbeat.studies.mfi_thorax import MFIThoraxRun

__all__ = ["datasets", "figures", "summary"]


def _f(x, nd=4):
    x = float(x)
    if not np.isfinite(x):
        return None
    return float(f"{x:.{nd}g}")


def _d(name: str, si, nd=5):
    """The registered quantity ``name`` of an SI value, in its display unit."""
    return _f(quantity(name).display(si), nd)


def _key(name: str, qualifier: str = "") -> str:
    return quantity(name).key(qualifier)


def summary(r: MFIThoraxRun) -> dict:
    """JSON-able summary (keys carry the display unit; blocks per study). The headline
    numbers of the case sit at the top: ``resonance_hz`` {flap, rotation}, ``l_min_mm``
    {material name: value}, ``rotation_deg_at_<phase>deg_phase``,
    ``force_resolution_uN``, ``tracking_rms_error_pct``."""
    d = r.resolved.design
    out: dict = {
        "case": d.meta.name,
        "source": r.resolved.source,
        "components": {
            "actuator": d.actuator.type,
            "drive": d.drive.type,
            "transmission": d.transmission.type,
            "wings": d.wings.type,
            "rotation": d.wings.rotation.type,
            "aerodynamics": d.aerodynamics.type,
        },  # fmt: skip
        "converged": r.success,
        "message": r.message,
    }
    m = r.thorax_modes
    if m is not None:
        f = m.natural_frequencies
        out[_key("resonance")] = {"flap": _f(f[0], 6), "rotation": _f(f[1], 6)}
    fl = r.flexures
    if fl is not None:
        out[_key("l_min")] = {k: _d("l_min", v.minimum_length) for k, v in fl.minima.items()}
    w = r.wing_differential
    if w is not None:
        phase = f"{np.degrees(w.spar_phase):g}".replace(".", "p").replace("-", "minus")
        out[_key("rotation", f"at_{phase}deg_phase")] = _d("rotation", w.rotation)
    s = r.force_sensing
    if s is not None:
        out[_key("force_resolution")] = _d("force_resolution", s.force_resolution)
    c = r.force_control
    if c is not None:
        out[_key("tracking_rms_error")] = _f(c[1].rms_error_pct, 4)
    # per study
    a = r.actuator
    if a is not None:
        out["actuator"] = {
            _key("voltage", "drive_amplitude"): _f(a.voltage, 5),
            _key("actuator_stiffness"): _d("actuator_stiffness", a.stiffness),
            _key("free_deflection", "at_drive_amplitude"): _d("free_deflection",
                                                              a.free_deflection),
            _key("blocked_force", "at_drive_amplitude"): _d("blocked_force", a.blocked_force),
        }  # fmt: skip
    t = r.two_stage
    if t is not None:
        out["two_stage"] = {
            _key("spar_swing"): _d("spar_swing", t.swing),
            _key("input_swing"): _d("input_swing", t.swing_deflection),
            _key("spar_angle", "singular"): [_d("spar_angle", a) for a in t.spar_range],
            _key("deflection", "singular"): [_d("deflection", x) for x in t.toggle_deflections],
            _key("transmission_ratio", "at_rest"): _f(t.ratio_at_rest, 5),
            _key("transmission_ratio", "min"): _f(t.min_ratio, 5),
            _key("deflection", "at_min_ratio"): _d("deflection", t.min_ratio_deflection),
            _key("transmission_ratio", "prototype"): _f(t.prototype_ratio, 5),
            _key("input_swing", "prototype"): _d("input_swing", t.prototype_swing_deflection),
            _key("cable_radius"): _d("cable_radius", t.cable_radius),
            _key("cable_spar_angle", "at_stroke"): [
                _d("cable_spar_angle", t.cable_spar_angle[0]),
                _d("cable_spar_angle", t.cable_spar_angle[-1]),
            ],
            _key("assembly_margin", "cable_min"): _f(np.min(t.cable_margin), 4),
        }
    if fl is not None:
        block = {
            _key("joint_angle"): _d("joint_angle", fl.joint_angle),
            _key("flexure_thickness"): _d("flexure_thickness", fl.thickness),
            "materials": {},
        }
        for k, v in fl.minima.items():
            block["materials"][k] = {
                "material": v.material,
                _key("yield_radius"): _d("yield_radius", v.yield_radius),
                _key("l_min"): _d("l_min", v.minimum_length),
                _key("poissons_ratio"): v.poissons_ratio,
                _key("l_min_floor"): _d("l_min_floor", v.floor_length),
                _key("poissons_ratio", "at_floor"): _f(v.floor_poissons_ratio, 4),
                _key("l_min", "reference"): (None if v.reference_length is None
                                             else _d("l_min", v.reference_length)),
                _key("poissons_ratio", "for_reference"): [_f(n, 4) for n in
                                                          v.reference_poissons_ratios],
            }  # fmt: skip
        block[_key("flexure_stiffness", "shortest")] = {
            f"{t_um:g}_um": _d("flexure_stiffness", k[0])
            for t_um, k in zip(fl.thicknesses * 1e6, fl.stiffness, strict=True)
        }
        if fl.fatigue is not None:
            fa = fl.fatigue
            block["fatigue"] = {
                _key("flexure_surface_stress"): _d("flexure_surface_stress", fa.stress),
                _key("fatigue_life"): _f(fa.life, 4),
                "life_relation": fa.life_relation,
                _key("required_cycles"): _f(fa.required_cycles, 4),
                "passes": bool(fa.passes),
                _key("lasting_flexure_length"): _d("lasting_flexure_length", fa.minimum_length),
                "message": fa.message,
            }
        out["flexures"] = block
    if m is not None:
        z = m.modes.damping_ratios
        out["thorax_modes"] = {
            _key("resonance"): {
                "flap": _f(m.natural_frequencies[0], 6),
                "rotation": _f(m.natural_frequencies[1], 6),
            },  # fmt: skip
            _key("modal_damping_ratio"): {
                "flap": _f(_flap_first(m, z)[0], 4),
                "rotation": _f(_flap_first(m, z)[1], 4),
            },  # fmt: skip
            _key("response_peak"): {
                "flap": _f(m.response.flap_peak_frequency, 5),
                "rotation": _f(m.response.rotation_peak_frequency, 5),
            },  # fmt: skip
        }
    if w is not None:
        out["wing_differential"] = {
            _key("spar_phase"): _d("spar_phase", w.spar_phase),
            _key("rotation", "exact"): _d("rotation", w.rotation),
            _key("rotation", "linear"): _d("rotation", w.rotation_linear),
            _key("rotation", "tangent_reading"): _d("rotation", w.rotation_tangent),
            _key("differential_ratio"): _f(w.ratio, 6),
            _key("spar_phase", "max"): _d("spar_phase", w.max_phase),
        }
    if r.trajectory is not None:
        traj, act = r.trajectory
        out["trajectory"] = {
            _key("frequency"): _f(traj.frequency, 5),
            _key("max_actuator_deflection", "leading"): _d("max_actuator_deflection",
                                                           np.max(np.abs(act.delta1))),
            _key("max_actuator_deflection", "lagging"): _d("max_actuator_deflection",
                                                           np.max(np.abs(act.delta2))),
            _key("deflection", "leading_range"): [_d("deflection", act.delta1.min()),
                                                  _d("deflection", act.delta1.max())],
            _key("deflection", "lagging_range"): [_d("deflection", act.delta2.min()),
                                                  _d("deflection", act.delta2.max())],
            _key("inverse_kinematics_error"): _d("inverse_kinematics_error", act.forward_error, 3),
        }  # fmt: skip
    if s is not None:
        out["force_sensing"] = {
            _key("force_resolution", "single_gauge"): _d("force_resolution", s.force_resolution),
            _key("force_resolution", "two_gauge"): _d("force_resolution", s.two_gauge_resolution),
            _key("moment_resolution"): _d("moment_resolution", s.moment_resolution),
        }
    if c is not None:
        loop, trk = c
        out["force_control"] = {
            _key("tracking_rms_error"): _f(trk.rms_error_pct, 4),
            _key("tracking_peak_error"): _f(trk.peak_error_pct, 4),
            _key("proportional_gain"): _f(loop.controller.proportional_gain, 5),
            _key("derivative_gain"): _d("derivative_gain", loop.controller.derivative_gain),
            _key("control_bandwidth"): _f(_loop_frequency(loop), 5),
            _key("plant_natural_frequency"): _f(loop.plant.natural_frequency, 5),
        }
    ss = r.steady_state
    if ss is not None:
        sol, c = ss.run.solution, ss.run.cycle
        block = {
            _key("drive_frequency"): _f(1.0 / sol.period, 5) if sol.success else None,
            "converged": bool(sol.success),
            "message": sol.message,
            _key("resonance", "components"): {"flap": _f(ss.natural_frequencies[0], 5),
                                              "rotation": _f(ss.natural_frequencies[1], 5)},
            _key("stroke_amp", "linear_model"): _d("stroke_amp", ss.linear_stroke_amplitude),
            _key("rotation_amp", "linear_model"): _d("rotation_amp", ss.linear_rotation_amplitude),
            _key("max_actuator_deflection", "linear_model"): _d(
                "max_actuator_deflection", np.max(np.abs(ss.linear_deflection))),
        }  # fmt: skip
        if c is not None:
            t = np.asarray(c.time)
            mean = lambda v: np.trapezoid(v, t) / (t[-1] - t[0])  # noqa: E731
            block.update({
                _key("stroke_amp"): _d("stroke_amp", c.stroke_pp[0] / 2),
                _key("rotation_amp"): _d("rotation_amp", c.rotation_amplitude[0]),
                _key("stroke_amp", "linear_map"): _d("stroke_amp", np.ptp(ss.mapped_stroke) / 2),
                _key("rotation_amp", "linear_map"): _d("rotation_amp",
                                                       np.max(np.abs(ss.mapped_rotation))),
                _key("max_actuator_deflection"): _d("max_actuator_deflection",
                                                    np.max(np.abs(ss.deflection))),
                _key("spar_phase", "max"): _d("spar_phase", np.max(np.abs(ss.spar_phase))),
                _key("spar_phase", "limit"): _d("spar_phase", ss.max_phase),
                _key("max_floquet_multiplier"): _f(sol.max_multiplier, 6),
                "stable": bool(sol.stable),
                _key("mean_lift", "per_wing"): _d("mean_lift", c.mean_lift[0]),
                _key("mean_actuator_power"): _d("mean_actuator_power", mean(ss.run.power["actuator"])),
                _key("power_balance_residual"): _f(ss.run.power_balance_residual, 3),
            })  # fmt: skip
        out["thorax_steady_state"] = block
    sc = r.stroke_control
    if sc is not None:
        k = sc.run
        last = slice(-10, None)
        out["stroke_control"] = {
            "success": bool(k.success),
            "message": k.message,
            _key("stroke_amp", "target"): _d("stroke_amp", k.target),
            _key("stroke_amp", "final"): _d("stroke_amp", k.amplitude[-1]),
            _key("stroke_amp", "rms_error_last_10"): _d(
                "stroke_amp", np.sqrt(np.mean(np.asarray(k.error[last]) ** 2))),
            _key("voltage", "final"): _f(k.command[-1], 5),
            _key("voltage", "initial"): _f(k.command[0], 5),
            _key("settled_stroke"): k.settled_stroke,
            "saturated": bool(k.saturated),
            _key("stroke_gain"): _d("stroke_gain", sc.gain),
            _key("proportional_gain", "per_stroke"): _f(sc.loop.controller.proportional_gain, 5),
        }  # fmt: skip
    return out


def _flap_first(m, values):
    """Per-mode values in (flap, rotation) order: the flapping mode is the in-phase one."""
    shapes = np.asarray(m.modes.mode_shapes)
    in_phase = [abs(shapes[0, i] + shapes[1, i]) > abs(shapes[0, i] - shapes[1, i])
                for i in range(shapes.shape[1])]  # fmt: skip
    flap = in_phase.index(True)
    return values[flap], values[1 - flap]


def _loop_frequency(loop) -> float:
    """Closed-loop natural frequency |p| / 2π [Hz] of the force loop."""
    return float(np.abs(loop.closed_loop_poles()[0]) / (2 * np.pi))


# ----------------------------------------------------------------------------------------
# datasets
# ----------------------------------------------------------------------------------------
def _v(dims, values, name):
    return (dims, np.asarray(values, dtype=float), quantity(name).attrs())


def datasets(r: MFIThoraxRun) -> dict[str, xr.Dataset]:
    """One dataset per study (SI, ``units`` and ``long_name`` on every variable)."""
    from wingbeat import __version__

    out = {}
    meta = {"design": r.resolved.source, "wingbeat_version": __version__}
    t = r.two_stage
    if t is not None:
        out["two_stage"] = xr.Dataset(
            {"spar_angle": _v("deflection", t.spar_angle, "spar_angle"),
             "spar_ratio": _v("deflection", t.ratio, "spar_ratio"),
             "assembly_margin": _v("deflection", t.margin, "assembly_margin")},
            coords={"deflection": _v("deflection", t.deflection, "deflection")},
            attrs={**meta, "cable_radius_m": t.cable_radius},
        )  # fmt: skip
        out["cable_four_bar"] = xr.Dataset(
            {"cable_spar_angle": _v("cable_deflection", t.cable_spar_angle, "cable_spar_angle"),
             "assembly_margin": _v("cable_deflection", t.cable_margin, "assembly_margin")},
            coords={"cable_deflection": _v("cable_deflection", t.cable_deflection,
                                           "cable_deflection")},
            attrs={**meta, "cable_radius_m": t.cable_radius},
        )  # fmt: skip
    fl = r.flexures
    if fl is not None:
        out["flexure_stiffness"] = xr.Dataset(
            {"flexure_stiffness": _v(("flexure_thickness", "flexure_length"), fl.stiffness,
                                     "flexure_stiffness")},
            coords={"flexure_thickness": _v("flexure_thickness", fl.thicknesses,
                                            "flexure_thickness"),
                    "flexure_length": _v("flexure_length", fl.lengths, "flexure_length")},
            attrs={**meta, "material": fl.stiffness_material, "width_m": fl.width},
        )  # fmt: skip
    m = r.thorax_modes
    if m is not None:
        resp = m.response
        data = {}
        for mode, g in (("flap", resp.flap), ("rotation", resp.rotation)):
            g = np.asarray(g)
            data[f"relative_response_{mode}"] = _v("frequency", np.abs(g) / np.abs(g[0]),
                                                  "relative_response")  # fmt: skip
            data[f"response_phase_{mode}"] = _v("frequency", np.unwrap(np.angle(g)),
                                               "response_phase")  # fmt: skip
        out["frequency_response"] = xr.Dataset(
            data, coords={"frequency": _v("frequency", m.frequencies, "frequency")},
            attrs={**meta, "natural_frequencies_hz": np.asarray(m.natural_frequencies)},
        )  # fmt: skip
    w = r.wing_differential
    if w is not None:
        out["wing_differential"] = xr.Dataset(
            {"rotation": _v("spar_phase", w.rotations, "rotation"),
             "rotation_linear": _v("spar_phase", w.rotations_linear, "rotation")},
            coords={"spar_phase": _v("spar_phase", w.phases, "spar_phase")},
            attrs={**meta, "ratio_L_over_h": w.ratio},
        )  # fmt: skip
    if r.trajectory is not None:
        _, a = r.trajectory
        out["trajectory"] = xr.Dataset(
            {"stroke": _v("time", a.flap, "stroke"), "rotation": _v("time", a.rotation, "rotation"),
             "spar_angle_leading": _v("time", a.alpha1, "spar_angle"),
             "spar_angle_lagging": _v("time", a.alpha2, "spar_angle"),
             "deflection_leading": _v("time", a.delta1, "deflection"),
             "deflection_lagging": _v("time", a.delta2, "deflection")},
            coords={"time": _v("time", a.time, "time")},
            attrs={**meta, "forward_error_rad": a.forward_error},
        )  # fmt: skip
    ss = r.steady_state
    if ss is not None and ss.run.cycle is not None:
        ds = annotate(steady_cycle.datasets(ss.run)["steady_state"])
        # the four actuators' outputs as one (time, actuator) variable each
        names = [v for v in ds.data_vars if str(v).startswith("actuator_")]
        fields = sorted({str(v).split("_", 2)[2] for v in names})
        ds = ds.drop_vars(names).assign_coords(actuator=list(INPUTS))
        attrs = {"deflection": quantity("deflection").attrs(),
                 "drive_force": quantity("drive_force").attrs(),
                 "velocity": {"units": "m/s", "long_name": "actuator tip velocity"},
                 "power": {"units": "W", "long_name": "actuator power"}}  # fmt: skip
        for f in fields:
            v = np.stack([ss.run.outputs[f"actuator_{k}_{f}"] for k in range(len(INPUTS))], -1)
            ds[f"actuator_{f}"] = (("time", "actuator"), v,
                                   attrs.get(f, {"units": "1", "long_name": f"actuator {f}"}))  # fmt: skip
        ds["stroke_linear_map"] = ("time", ss.mapped_stroke, quantity("stroke").attrs())
        ds["rotation_linear_map"] = ("time", ss.mapped_rotation, quantity("rotation").attrs())
        ds["spar_phase"] = ("time", ss.spar_phase, quantity("spar_phase").attrs())
        out["thorax_steady_state"] = ds
    sc = r.stroke_control
    if sc is not None:
        ds = sc.run.to_xarray().rename({"stroke": "stroke_number", "amplitude": "stroke_amp",
                                        "phi": "stroke"})  # fmt: skip
        ds["stroke_amp"].attrs.update(quantity("stroke_amp").attrs())
        ds["stroke"].attrs.update(quantity("stroke").attrs())
        ds.attrs.update(meta)
        out["stroke_control"] = ds
    c = r.force_control
    if c is not None:
        _, k = c
        out["force_tracking"] = xr.Dataset(
            {"reference_force": _v("time", k.reference, "reference_force"),
             "sensed_force": _v("time", k.force, "sensed_force"),
             "command_force": _v("time", k.command, "command_force")},
            coords={"time": _v("time", k.time, "time")},
            attrs={**meta, "status": "success" if k.success else "failed",
                   "message": k.message},
        )  # fmt: skip
    return out


# ----------------------------------------------------------------------------------------
# figures
# ----------------------------------------------------------------------------------------
def figures(r: MFIThoraxRun) -> dict:
    """The figures of every study that ran."""
    out = {}
    if r.two_stage is not None:
        out["two_stage"] = _fig_two_stage(r)
    if r.flexures is not None:
        out["flexure_stiffness"] = _fig_flexures(r)
    if r.thorax_modes is not None:
        out["frequency_response"] = _fig_response(r)
    if r.wing_differential is not None:
        out["wing_differential"] = _fig_differential(r)
    if r.trajectory is not None:
        out["trajectory"] = _fig_trajectory(r)
    if r.force_control is not None:
        out["force_tracking"] = _fig_tracking(r)
    if r.steady_state is not None and r.steady_state.run.cycle is not None:
        out["thorax_steady_state"] = _fig_steady(r)
    if r.stroke_control is not None and len(r.stroke_control.run.amplitude):
        out["stroke_control"] = _fig_stroke_control(r)
    return out


@style.styled
def _fig_two_stage(r: MFIThoraxRun):
    t = r.two_stage
    fig, ax = style.figure(style.TWO_COLUMN, 2.8, 1, 3)
    qx, qa, qr = quantity("deflection"), quantity("spar_angle"), quantity("spar_ratio")
    x = qx.display(t.deflection)
    ax[0].plot(x, qa.display(t.spar_angle), color=style.CYCLE[0])
    for xs in qx.display(t.toggle_deflections):
        ax[0].axvline(xs, color="0.5", ls=":", lw=0.8)
    ax[0].set(xlabel=qx.label, ylabel=qa.label,
              title=f"{np.degrees(t.swing):.1f}° over {qx.display(t.swing_deflection):.1f} µm")  # fmt: skip
    ax[1].semilogy(x, t.ratio, color=style.CYCLE[1])
    ax[1].axhline(t.ratio_at_rest, color="0.5", ls="--", lw=0.8)
    ax[1].set(xlabel=qx.label, ylabel=qr.label,
              title=f"at rest {t.ratio_at_rest * 1e-6:.4f} rad/µm")  # fmt: skip
    qc, qca = quantity("cable_deflection"), quantity("cable_spar_angle")
    ax[2].plot(qc.display(t.cable_deflection), qca.display(t.cable_spar_angle),
               color=style.CYCLE[2])  # fmt: skip
    ax[2].set(xlabel=qc.label, ylabel=qca.label,
              title=f"cable-driven, lever arm {t.cable_radius * 1e3:.2f} mm")  # fmt: skip
    fig.suptitle("Two-stage amplification: spar angle, transmission ratio (dotted: singular "
                 "positions) and the cable-driven variant")  # fmt: skip
    return fig


@style.styled
def _fig_flexures(r: MFIThoraxRun):
    fl = r.flexures
    fig, ax = style.figure(style.ONE_COLUMN, 2.8)
    ql, qk = quantity("flexure_length"), quantity("flexure_stiffness")
    for i, (th, k) in enumerate(zip(fl.thicknesses, fl.stiffness, strict=True)):
        ax.semilogy(ql.display(fl.lengths), qk.display(k), color=style.CYCLE[i % len(style.CYCLE)],
                    label=f"t = {th * 1e6:g} µm")  # fmt: skip
    ax.set(xlabel=ql.label, ylabel=qk.label)
    ax.legend(loc="upper right")
    fig.suptitle(f"Flexure stiffness κ = EI/l, {fl.width * 1e3:g} mm wide {fl.stiffness_material}")
    return fig


@style.styled
def _fig_response(r: MFIThoraxRun):
    m = r.thorax_modes
    fig, ax = style.figure(style.TWO_COLUMN, 3.6, 2, 2, sharex=True)
    qm, qp = quantity("relative_response"), quantity("response_phase")
    names = {"flap": "flapping mode (in phase)", "rotation": "rotation mode (out of phase)"}
    for j, (mode, g, f0) in enumerate((("flap", m.response.flap, m.natural_frequencies[0]),
                                       ("rotation", m.response.rotation,
                                        m.natural_frequencies[1]))):  # fmt: skip
        g = np.asarray(g)
        ax[0, j].semilogy(m.frequencies, np.abs(g) / np.abs(g[0]), color=style.CYCLE[j])
        ax[0, j].yaxis.set_minor_formatter(NullFormatter())
        ax[1, j].plot(m.frequencies, qp.display(np.unwrap(np.angle(g))), color=style.CYCLE[j])
        for a in ax[:, j]:
            a.axvline(f0, color="0.5", ls=":", lw=0.8)
        ax[0, j].set(ylabel=qm.label, title=f"{names[mode]}: f = {f0:.1f} Hz (eq. 7)")
        ax[1, j].set(xlabel=quantity("drive_frequency").label,
                     ylabel=qp.label)  # fmt: skip
    fig.suptitle("Linear 2-DOF thorax, eqs. (4)–(7): frequency response of each mode")
    return fig


@style.styled
def _fig_differential(r: MFIThoraxRun):
    w = r.wing_differential
    fig, ax = style.figure(style.ONE_COLUMN, 2.8)
    qd, qr = quantity("spar_phase"), quantity("rotation")
    ax.plot(qd.display(w.phases), qr.display(w.rotations), color=style.CYCLE[0],
            label="exact: sin β = (L/h) sin Δ")  # fmt: skip
    ax.plot(qd.display(w.phases), qr.display(w.rotations_linear), "--", color=style.CYCLE[1],
            label="linear: β = (L/h) Δ")  # fmt: skip
    ax.plot([qd.display(w.spar_phase)], [qr.display(w.rotation)], "o", color=style.CYCLE[0])
    ax.set(xlabel=qd.label, ylabel=qr.label, ylim=(-100, 100))
    style.legend_below(ax, ncols=1)
    fig.suptitle(f"Wing differential, L = {w.spar_length * 1e3:g} mm, h = "
                 f"{w.spar_separation * 1e3:g} mm: β = {np.degrees(w.rotation):.1f}° at "
                 f"Δ = {np.degrees(w.spar_phase):g}°")  # fmt: skip
    return fig


@style.styled
def _fig_trajectory(r: MFIThoraxRun):
    traj, a = r.trajectory
    fig, ax = style.figure(style.ONE_COLUMN, 4.0, 2, 1, sharex=True)
    qa, qd, qt = quantity("stroke"), quantity("deflection"), quantity("cycle_phase")
    phase = a.time * traj.frequency
    ax[0].plot(phase, qa.display(a.flap), color=style.CYCLE[0], label="stroke α")
    ax[0].plot(phase, qa.display(a.rotation), "--", color=style.CYCLE[1], label="rotation β")
    ax[0].set(ylabel="wing angle [deg]")
    ax[0].legend(loc="lower left", ncols=2)
    ax[1].plot(phase, qd.display(a.delta1), color=style.CYCLE[2], label="leading spar δ1")
    ax[1].plot(phase, qd.display(a.delta2), "--", color=style.CYCLE[3], label="lagging spar δ2")
    ax[1].set(xlabel=qt.label, ylabel=qd.label)
    ax[1].legend(loc="lower left", ncols=2)
    fig.suptitle(f"Trajectory at {traj.frequency:g} Hz and its actuator deflections "
                 "(inverse kinematics)")  # fmt: skip
    return fig


@style.styled
def _fig_tracking(r: MFIThoraxRun):
    loop, k = r.force_control
    fig, ax = style.figure(style.ONE_COLUMN, 4.0, 2, 1, sharex=True)
    qt, qf = quantity("time"), quantity("sensed_force")
    t = qt.display(k.time)
    ax[0].plot(t, quantity("reference_force").display(k.reference), "--", color="0.3",
               label="reference")  # fmt: skip
    ax[0].plot(t, qf.display(k.force), color=style.CYCLE[0], label="sensed k_s x")
    ax[0].set(ylabel="spar force [mN]")
    ax[0].legend(loc="lower left", ncols=2)
    ax[1].plot(t, qf.display(k.force - k.reference), color=style.CYCLE[1])
    ax[1].set(xlabel=qt.label, ylabel="tracking error [mN]")
    fig.suptitle(f"PD force tracking, K_p = {float(loop.controller.proportional_gain):.3g}, "
                 f"K_d = {float(loop.controller.derivative_gain) * 1e3:.3g} ms: RMS "
                 f"{k.rms_error_pct:.2f} %, peak {k.peak_error_pct:.2f} % of the range")  # fmt: skip
    return fig


@style.styled
def _fig_steady(r: MFIThoraxRun):
    ss = r.steady_state
    c = ss.run.cycle
    phase = np.asarray(c.time) / c.period
    fig, ax = style.figure(style.TWO_COLUMN, 4.2, 3, 1, sharex=True)
    qs, qr, qd = quantity("stroke"), quantity("rotation"), quantity("deflection")
    ax[0].plot(phase, qs.display(np.asarray(c.stroke)[:, 0]), color=style.CYCLE[0],
               label="exact transmission and differential")  # fmt: skip
    ax[0].plot(phase, qs.display(ss.mapped_stroke), "--", color=style.CYCLE[1],
               label="linear maps on the same deflections")  # fmt: skip
    ax[0].set(ylabel=qs.label)
    ax[0].legend(loc="lower left", ncols=2)
    ax[1].plot(phase, qr.display(np.asarray(c.rotation)[:, 0]), color=style.CYCLE[0])
    ax[1].plot(phase, qr.display(ss.mapped_rotation), "--", color=style.CYCLE[1])
    ax[1].set(ylabel=qr.label)
    ax[2].plot(phase, qd.display(ss.deflection[:, 0]), color=style.CYCLE[2], label="leading spar")
    ax[2].plot(phase, qd.display(ss.deflection[:, 1]), "--", color=style.CYCLE[3],
               label="lagging spar")  # fmt: skip
    ax[2].set(xlabel=quantity("cycle_phase").label, ylabel=qd.label)
    ax[2].legend(loc="lower left", ncols=2)
    f = 1.0 / c.period
    fig.suptitle(f"Nonlinear thorax at {f:.3g} Hz, left wing: steady cycle (largest Floquet "
                 f"multiplier {ss.run.solution.max_multiplier:.4f})")  # fmt: skip
    return fig


@style.styled
def _fig_stroke_control(r: MFIThoraxRun):
    sc = r.stroke_control
    k = sc.run
    fig, ax = style.figure(style.ONE_COLUMN, 3.8, 2, 1, sharex=True)
    qa = quantity("stroke_amp")
    n = np.arange(len(k.amplitude))
    ax[0].plot(n, qa.display(np.asarray(k.amplitude)), "o-", ms=2.5, color=style.CYCLE[0],
               label="measured, left wing")  # fmt: skip
    ax[0].axhline(qa.display(k.target), color="0.3", ls="--", lw=0.8, label="target")
    ax[0].set(ylabel=qa.label)
    ax[0].legend(loc="lower right")
    ax[1].step(n, k.command, where="post", color=style.CYCLE[1])
    ax[1].set(xlabel=quantity("stroke_number").label, ylabel="drive amplitude [V]")
    style.integer_ticks(ax[1].xaxis)
    fig.suptitle(f"Stroke-by-stroke amplitude control on the nonlinear thorax "
                 f"(K_p = {float(sc.loop.controller.proportional_gain):.3g} V/rad per stroke)")  # fmt: skip
    return fig
