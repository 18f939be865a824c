"""Piezoelectric bending (cantilever) actuators.

Two levels of model:

* :class:`LinearPiezoActuator` — the lumped first-bending-mode model used for
  resonant flapping drives (Sreetharan & Wood 2010): a grounded spring ``k_a`` in
  parallel with a force proportional to the drive voltage, ``F = f_V V + F_0``.
  Sreetharan & Wood report ``k_a = 467 mN/mm`` and a 120 mN force amplitude at a
  100 V drive amplitude.
* :class:`BendingActuator` — a static calculator for a laminated cantilever of
  piezoelectric and passive layers (after Wood, Steltz & Fearing, "Optimal energy
  density piezoelectric bending actuators", Sens. Actuators A 119 (2005) 476–488).
  It uses the 1-D (Euler–Bernoulli) laminated-beam form of classical laminate
  theory, per unit width with each layer's own modulus, rather than the full
  2-D A, B, D plate matrices; an optional ``plate`` flag gives the wide-plate
  (cylindrical bending) limit. See the class docstring for the formulas.

Sign convention for :class:`BendingActuator`: layers are listed bottom to top,
``z`` is measured up from the bottom surface, and deflection, curvature and
blocked force are positive toward the top (``+z``). A layer whose free strain
``d31 E3`` is negative (PZT, ``d31 < 0``, field along the poling) contracts and,
if above the neutral axis, bends the tip up.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass

import equinox as eqx
import jax.numpy as jnp

from wingbeat.concrete import passing, real_scalar
from wingbeat.errors import ParameterError

__all__ = [
    "BendingActuator",
    "Layer",
    "LinearPiezoActuator",
    "sinusoidal_voltage",
]


def _is_real(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _positive(key: str, value: object, unit: str) -> float:
    v = real_scalar(value)
    if v is None or not (math.isfinite(v) and v > 0):
        raise ParameterError(key, value, "must be positive and finite", f"a float > 0 {unit}")
    return passing(value, v)


def _nonnegative(key: str, value: object, unit: str) -> float:
    v = real_scalar(value)
    if v is None or not (math.isfinite(v) and v >= 0):
        raise ParameterError(key, value, "must be non-negative and finite", f"a float >= 0 {unit}")
    return passing(value, v)


def _finite(key: str, value: object, unit: str) -> float:
    v = real_scalar(value)
    if v is None or not math.isfinite(v):
        raise ParameterError(key, value, "must be finite", f"a float {unit}")
    return passing(value, v)


def _check_signal(key: str, value, unit: str):
    """Scalars must be finite; arrays are passed through unchecked (may be traced)."""
    if isinstance(value, bool):
        raise ParameterError(key, value, "must be a number", f"a float or array {unit}")
    if isinstance(value, numbers.Real) and not math.isfinite(value):
        raise ParameterError(key, value, "must be finite", f"a float or array {unit}")
    return value


def sinusoidal_voltage(t, amplitude, frequency, offset=0.0, phase=0.0):
    """Sinusoidal drive ``V(t) = offset + amplitude sin(2π f t + phase)`` [V].

    Parameters
    ----------
    t : float or array
        Time [s].
    amplitude : float or array
        Voltage amplitude [V].
    frequency : float or array
        Drive frequency f [Hz] (cycles per second, not rad/s).
    offset : float or array, optional
        DC offset (bias) [V]. Default 0.
    phase : float or array, optional
        Phase [rad]. Default 0.

    Returns
    -------
    jax.Array
        Voltage [V], broadcast over the inputs (JAX-traceable).
    """
    return offset + amplitude * jnp.sin(2.0 * jnp.pi * frequency * t + phase)


class LinearPiezoActuator(eqx.Module):
    """Lumped piezo bender: grounded spring in parallel with a voltage-driven force.

    First-bending-mode model of Sreetharan & Wood (2010): at the actuator tip the
    transmission sees the drive force ``F(V) = f_V V + F_0`` plus the actuator's own
    spring ``−k_a x``. Actuator mass and damping are left to the caller's dynamics.

    Parameters
    ----------
    stiffness : float
        Tip stiffness k_a [N/m], > 0 (Sreetharan & Wood: 467 N/m).
    force_per_volt : float
        Force per drive volt f_V [N/V], finite and non-zero (Sreetharan & Wood:
        0.12 N / 100 V = 1.2e-3 N/V).
    bias_force : float, optional
        Constant force F_0 [N] (e.g. from a DC bias voltage). Default 0.

    Raises
    ------
    DesignError
        If a constant is out of range (key ``actuator.<field>``).
    """

    stiffness: float
    force_per_volt: float
    bias_force: float = 0.0

    def __check_init__(self):
        checks = {
            "stiffness": (self.stiffness, "a finite value > 0 [N/m]"),
            "force_per_volt": (self.force_per_volt, "a finite non-zero value [N/V]"),
            "bias_force": (self.bias_force, "a finite value [N]"),
        }
        for name, (value, allowed) in checks.items():
            if isinstance(value, bool):
                raise ParameterError(f"{name}", value, "invalid actuator constant", allowed)
            try:
                v = float(value)
            except TypeError:  # traced inside jit/grad: validated at the boundary
                return
            bad = not math.isfinite(v)
            bad |= name == "stiffness" and v <= 0
            bad |= name == "force_per_volt" and v == 0
            if bad:
                raise ParameterError(f"{name}", value, "invalid actuator constant", allowed)

    @classmethod
    def from_force_amplitude(
        cls,
        stiffness: float,
        force_amplitude: float,
        voltage_amplitude: float,
        bias_force: float = 0.0,
    ) -> LinearPiezoActuator:
        """Actuator whose drive force has ``force_amplitude`` at ``voltage_amplitude``.

        Parameters
        ----------
        stiffness : float
            k_a [N/m], > 0.
        force_amplitude : float
            Drive force amplitude [N], > 0.
        voltage_amplitude : float
            Drive voltage amplitude giving it [V], > 0.
        bias_force : float, optional
            F_0 [N]. Default 0.

        Returns
        -------
        LinearPiezoActuator
            With ``force_per_volt = force_amplitude / voltage_amplitude``.
        """
        f = _positive("force_amplitude", force_amplitude, "[N]")
        v = _positive("voltage_amplitude", voltage_amplitude, "[V]")
        return cls(stiffness=stiffness, force_per_volt=f / v, bias_force=bias_force)

    @classmethod
    def from_bending_actuator(
        cls, actuator: BendingActuator, bias_force: float = 0.0
    ) -> LinearPiezoActuator:
        """Lumped model of a laminated bender: its tip stiffness and blocked force per volt.

        Parameters
        ----------
        actuator : BendingActuator
            Must have ``field_per_volt`` set.
        bias_force : float, optional
            F_0 [N]. Default 0.

        Returns
        -------
        LinearPiezoActuator
            ``stiffness = actuator.stiffness``,
            ``force_per_volt = actuator.blocked_force(1 V)``.
        """
        if not isinstance(actuator, BendingActuator):
            raise ParameterError("actuator", actuator, "must be a BendingActuator")
        return cls(
            stiffness=actuator.stiffness,
            force_per_volt=float(actuator.blocked_force(1.0)),
            bias_force=bias_force,
        )

    def force(self, voltage):
        """Drive force on the transmission ``f_V V + F_0`` [N] (spring excluded).

        Parameters
        ----------
        voltage : float or array
            Drive voltage [V].
        """
        return self.force_per_volt * voltage + self.bias_force

    def spring_force(self, x):
        """Actuator spring force ``−k_a x`` [N] at tip displacement ``x`` [m]."""
        return -self.stiffness * x

    def potential(self, x):
        """Actuator spring energy ``½ k_a x²`` [J] at tip displacement ``x`` [m]."""
        return 0.5 * self.stiffness * x**2

    def free_deflection(self, voltage):
        """Unloaded static tip displacement ``F(V) / k_a`` [m] at ``voltage`` [V]."""
        return self.force(voltage) / self.stiffness

    # -- actuator protocol (docs/architecture.md): force law + path ------------------------
    has_inertia = False  # actuator mass neglected (first-bending-mode model)

    def kinetic_energy(self, x, x_dot):
        """Kinetic energy of the actuator itself [J]: 0 (its mass is neglected)."""
        return 0.0 * x_dot

    def generalized_force(self, u, x, x_dot):
        """Force on the actuator coordinate [N] at drive voltage ``u`` [V] (the spring is
        in :meth:`potential`)."""
        return self.force(u)

    def outputs(self, u, x, x_dot):
        """Named actuator quantities for reports: drive force [N], tip deflection [m],
        tip velocity [m/s], mechanical power delivered [W]."""
        f = self.force(u)
        return {"drive_force": f, "deflection": x, "velocity": x_dot, "power": f * x_dot}


@dataclass(frozen=True)
class Layer:
    """One layer of a laminated bending actuator.

    Parameters
    ----------
    thickness : float
        Layer thickness [m], > 0.
    youngs_modulus : float
        In-plane Young's modulus along the actuator length [Pa], > 0.
    d31 : float, optional
        Transverse piezoelectric coefficient [m/V] (free strain along the length
        per unit field through the thickness); 0 for a passive layer. PZT has
        ``d31 < 0`` for a field along its poling. Default 0.
    poissons_ratio : float, optional
        ν [-], 0 ≤ ν < 0.5; used only with ``BendingActuator(plate=True)``.
        Default 0.3.
    name : str, optional
        Label, e.g. ``"PZT-5H"``. Default ``"layer"``.
    density : float or None, optional
        Density [kg/m^3], > 0; needed only for mass and energy density. Default None.

    Raises
    ------
    DesignError
        If a value is out of range (key ``layer.<field>``).
    """

    thickness: float
    youngs_modulus: float
    d31: float = 0.0
    poissons_ratio: float = 0.3
    name: str = "layer"
    density: float | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "thickness", _positive("thickness", self.thickness, "[m]"))
        set_(self, "youngs_modulus", _positive("youngs_modulus", self.youngs_modulus, "[Pa]"))
        set_(self, "d31", _finite("d31", self.d31, "[m/V]"))
        nu = self.poissons_ratio
        if not _is_real(nu) or not (math.isfinite(nu) and 0.0 <= nu < 0.5):
            raise ParameterError("poissons_ratio", nu, "invalid Poisson's ratio", "0 <= nu < 0.5")
        set_(self, "poissons_ratio", float(nu))
        if not isinstance(self.name, str) or not self.name.strip():
            raise ParameterError("name", self.name, "must be a non-empty string")
        if self.density is not None:
            set_(self, "density", _positive("density", self.density, "[kg/m^3]"))


@dataclass(frozen=True)
class BendingActuator:
    """Rectangular laminated cantilever bender (clamped at ``x = 0``), static model.

    1-D laminated-beam theory (Euler–Bernoulli, perfect bonding, linear
    piezoelectricity, uniaxial stress along the length), per unit width. With layer
    ``i`` between ``z_i`` and ``z_{i+1}`` (measured up from the bottom surface),
    effective modulus ``Ē_i`` and free strain ``Λ_i = d31_i E3_i``:

    * neutral axis (modulus-weighted centroid) ``z_n = Σ Ē_i ∫ z dz / Σ Ē_i h_i``;
    * bending rigidity per width ``D = Σ Ē_i ∫ (z − z_n)² dz`` [N m];
    * piezoelectric moment per width ``M_p = Σ Ē_i Λ_i ∫ (z − z_n) dz`` [N];
    * free (unloaded) curvature, uniform along the active length, ``c = −M_p / D``
      [1/m] (positive: bending toward ``+z``);
    * free tip deflection, with a rigid passive extension ``L_e`` beyond the active
      length ``L``, ``δ = c L (L/2 + L_e)`` [m];
    * tip stiffness at the end of the extension
      ``k = D w / (L³/3 + L² L_e + L L_e²)`` (``3 D w / L³`` for ``L_e = 0``) [N/m];
    * blocked force ``F_b = k δ`` [N] (the tip force that holds the tip at zero
      deflection), energy ``½ F_b δ`` [J].

    With ``plate=True`` the wide-plate (cylindrical bending, ``ε_y = κ_y = 0``) limit
    is used instead: ``Ē_i = E_i / (1 − ν_i²)`` and, for an in-plane isotropic free
    strain (``d32 = d31``), ``Λ_i = (1 + ν_i) d31_i E3_i``. Default False:
    ``Ē_i = E_i``, ``Λ_i = d31_i E3_i``. Wood, Steltz & Fearing (2005) use the full
    2-D laminate (A, B, D) form with orthotropic plies and also tapered plan
    forms; neither is modelled here (rectangular plan form only).

    Parameters
    ----------
    layers : tuple of Layer
        The stack, bottom to top; at least one layer.
    length : float
        Active (laminated) length L [m], > 0.
    width : float
        Width w [m], > 0.
    extension_length : float, optional
        Rigid passive extension L_e beyond the active length [m], ≥ 0. Default 0.
    field_per_volt : tuple of float or None, optional
        Drive mode: the field in each layer per drive volt, ``E3_i / V`` [1/m]
        (e.g. ``1/t_i`` for a layer with the full voltage across it, 0 for an
        unpowered or passive layer). Needed to call the methods with ``voltage``;
        otherwise pass ``fields`` directly. Default None.
    plate : bool, optional
        Wide-plate (cylindrical bending) limit; see above. Default False.

    Raises
    ------
    DesignError
        If a value is out of range (key ``actuator.<field>``).
    """

    layers: tuple[Layer, ...]
    length: float
    width: float
    extension_length: float = 0.0
    field_per_volt: tuple[float, ...] | None = None
    plate: bool = False

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        layers = self.layers
        if (
            isinstance(layers, str | bytes)
            or not isinstance(layers, Sequence)
            or len(layers) == 0
            or not all(isinstance(lay, Layer) for lay in layers)
        ):
            raise ParameterError(
                "layers",
                layers,
                "must be a non-empty sequence of Layer",
                "tuple[Layer, ...]",
            )
        set_(self, "layers", tuple(layers))
        set_(self, "length", _positive("length", self.length, "[m]"))
        set_(self, "width", _positive("width", self.width, "[m]"))
        set_(
            self,
            "extension_length",
            _nonnegative("extension_length", self.extension_length, "[m]"),
        )
        if self.field_per_volt is not None:
            fpv = self.field_per_volt
            if (
                isinstance(fpv, str | bytes)
                or not isinstance(fpv, Sequence)
                or len(fpv) != len(layers)
            ):
                raise ParameterError(
                    "field_per_volt",
                    fpv,
                    "must give one value per layer",
                    f"a sequence of {len(layers)} floats [1/m]",
                )
            set_(
                self,
                "field_per_volt",
                tuple(_finite("field_per_volt", f, "[1/m]") for f in fpv),
            )
        if not isinstance(self.plate, bool):
            raise ParameterError("plate", self.plate, "must be a bool", "True or False")

    @classmethod
    def bimorph(
        cls,
        piezo_thickness: float,
        piezo_modulus: float,
        d31: float,
        core_thickness: float,
        core_modulus: float | None,
        length: float,
        width: float,
        extension_length: float = 0.0,
        *,
        piezo_density: float | None = None,
        core_density: float | None = None,
        piezo_poissons_ratio: float = 0.3,
        core_poissons_ratio: float = 0.3,
        plate: bool = False,
    ) -> BendingActuator:
        """Symmetric piezo/core/piezo bimorph (e.g. PZT-5H / carbon fibre / PZT-5H).

        Drive mode: *alternating drive* — the drive voltage is applied across one
        piezo plate at a time, giving the field ``E3 = V / t_p`` in that plate,
        while the other plate is unpowered. The model puts the signed field in the
        top plate (``field_per_volt = (0, [0,] 1/t_p)``); in the physical
        alternating drive a negative stroke is made by powering the bottom plate
        along its poling instead, which for this mirror-symmetric stack gives
        exactly the mirrored deflection and force, so the results are the same.
        With ``d31 < 0`` a positive voltage bends the tip up (``+z``).

        Parameters
        ----------
        piezo_thickness : float
            Thickness t_p of each piezo plate [m], > 0.
        piezo_modulus : float
            Piezo Young's modulus [Pa], > 0 (PZT-5H ≈ 60 GPa).
        d31 : float
            Piezo d31 [m/V], finite (PZT-5H ≈ −2.7e-10 m/V).
        core_thickness : float
            Passive core thickness [m], ≥ 0 (0: no core, a plain two-plate bimorph).
        core_modulus : float or None
            Core Young's modulus [Pa], > 0; ignored (may be None) without a core.
        length, width : float
            Active length L and width w [m], > 0.
        extension_length : float, optional
            Rigid extension L_e [m], ≥ 0. Default 0.
        piezo_density, core_density : float or None, optional
            Densities [kg/m^3], for :attr:`mass` and :meth:`energy_density`.
        piezo_poissons_ratio, core_poissons_ratio : float, optional
            ν [-], used only with ``plate=True``. Default 0.3.
        plate : bool, optional
            Wide-plate limit. Default False.

        Returns
        -------
        BendingActuator
        """
        tp = _positive("piezo_thickness", piezo_thickness, "[m]")
        _positive("piezo_modulus", piezo_modulus, "[Pa]")
        _finite("d31", d31, "[m/V]")
        tc = _nonnegative("core_thickness", core_thickness, "[m]")

        def piezo(name: str) -> Layer:
            return Layer(tp, piezo_modulus, d31, piezo_poissons_ratio, name, piezo_density)

        layers = [piezo("piezo (bottom)")]
        fpv = [0.0]
        if tc > 0:
            em = _positive("core_modulus", core_modulus, "[Pa]")
            layers.append(Layer(tc, em, 0.0, core_poissons_ratio, "core", core_density))
            fpv.append(0.0)
        layers.append(piezo("piezo (top)"))
        fpv.append(1.0 / tp)
        return cls(
            layers=tuple(layers),
            length=length,
            width=width,
            extension_length=extension_length,
            field_per_volt=tuple(fpv),
            plate=plate,
        )

    @classmethod
    def unimorph(
        cls,
        piezo_thickness: float,
        piezo_modulus: float,
        d31: float,
        substrate_thickness: float,
        substrate_modulus: float,
        length: float,
        width: float,
        extension_length: float = 0.0,
        *,
        piezo_density: float | None = None,
        substrate_density: float | None = None,
        piezo_poissons_ratio: float = 0.3,
        substrate_poissons_ratio: float = 0.3,
        plate: bool = False,
    ) -> BendingActuator:
        """Piezo plate bonded on a passive substrate (e.g. PZN-PT or PZT on steel).

        Stack bottom to top: substrate, piezo; the drive voltage is across the piezo
        plate, ``E3 = V / t_p`` (``field_per_volt = (0, 1/t_p)``). With ``d31 < 0`` a
        positive voltage contracts the piezo and bends the tip up (toward the piezo,
        ``+z``). The closed forms it reduces to (Wang & Cross 1998, with
        ``A = E_s/E_p``, ``B = t_s/t_p``): free deflection
        ``3 L² |d31| V A B (1 + B) / (t_p² K)``, ``K = 1 + 4AB + 6AB² + 4AB³ + A²B⁴``,
        and blocked force ``3 E_p w t_p |d31| V A B (1 + B) / (4 L (1 + A B))``
        (``L_e = 0``; tested in ``tests/unit/test_piezo.py``).

        Parameters
        ----------
        piezo_thickness : float
            t_p [m], > 0 (the MFI's PZN-PT unimorph: 150 µm).
        piezo_modulus : float
            E_p [Pa], > 0.
        d31 : float
            Piezo d31 [m/V], finite.
        substrate_thickness : float
            t_s [m], > 0 (the MFI's: 50 µm steel).
        substrate_modulus : float
            E_s [Pa], > 0.
        length, width, extension_length, densities, Poisson's ratios, plate
            As for :meth:`bimorph`, with the substrate in place of the core
            (``substrate_density``, ``substrate_poissons_ratio``).

        Returns
        -------
        BendingActuator
        """
        tp = _positive("piezo_thickness", piezo_thickness, "[m]")
        _positive("piezo_modulus", piezo_modulus, "[Pa]")
        _finite("d31", d31, "[m/V]")
        ts = _positive("substrate_thickness", substrate_thickness, "[m]")
        es = _positive("substrate_modulus", substrate_modulus, "[Pa]")
        layers = (
            Layer(ts, es, 0.0, substrate_poissons_ratio, "substrate", substrate_density),
            Layer(tp, piezo_modulus, d31, piezo_poissons_ratio, "piezo", piezo_density),
        )
        return cls(
            layers=layers,
            length=length,
            width=width,
            extension_length=extension_length,
            field_per_volt=(0.0, 1.0 / tp),
            plate=plate,
        )

    # --- section properties -------------------------------------------------------

    @property
    def thickness(self) -> float:
        """Total stack thickness [m]."""
        return math.fsum(lay.thickness for lay in self.layers)

    @property
    def interfaces(self) -> tuple[float, ...]:
        """Layer boundaries ``z_0 = 0 < z_1 < … < z_n`` from the bottom surface [m]."""
        z = [0.0]
        for lay in self.layers:
            z.append(z[-1] + lay.thickness)
        return tuple(z)

    def _moduli(self) -> tuple[float, ...]:
        if self.plate:
            return tuple(lay.youngs_modulus / (1.0 - lay.poissons_ratio**2) for lay in self.layers)
        return tuple(lay.youngs_modulus for lay in self.layers)

    @property
    def neutral_axis(self) -> float:
        """Height of the neutral axis (modulus-weighted centroid) above the bottom [m]."""
        z = self.interfaces
        e = self._moduli()
        a = math.fsum(ei * (z[i + 1] - z[i]) for i, ei in enumerate(e))
        b = math.fsum(ei * (z[i + 1] ** 2 - z[i] ** 2) / 2.0 for i, ei in enumerate(e))
        return b / a

    @property
    def bending_rigidity(self) -> float:
        """Bending rigidity per width about the neutral axis, ``D = Σ Ē_i ∫ z² dz`` [N m]."""
        z = self.interfaces
        zn = self.neutral_axis
        return math.fsum(
            ei * ((z[i + 1] - zn) ** 3 - (z[i] - zn) ** 3) / 3.0
            for i, ei in enumerate(self._moduli())
        )

    @property
    def flexural_rigidity(self) -> float:
        """Section bending rigidity ``(EI)_eff = D w`` [N m^2]."""
        return self.bending_rigidity * self.width

    @property
    def compliance_length(self) -> float:
        """``L³/3 + L² L_e + L L_e²`` [m^3]: tip compliance times ``(EI)_eff``."""
        L, le = self.length, self.extension_length
        return L**3 / 3.0 + L**2 * le + L * le**2

    @property
    def stiffness(self) -> float:
        """Tip stiffness ``(EI)_eff / (L³/3 + L² L_e + L L_e²)`` [N/m].

        Equal to blocked force / free deflection.
        """
        return self.flexural_rigidity / self.compliance_length

    @property
    def mass(self) -> float:
        """Mass of the active length, ``w L Σ ρ_i t_i`` [kg]; needs every layer's density."""
        for i, lay in enumerate(self.layers):
            if lay.density is None:
                raise ParameterError(
                    f"layers[{i}].density",
                    None,
                    "needed for the mass",
                    "a float > 0 [kg/m^3]",
                )
        return (
            self.width * self.length * math.fsum(lay.density * lay.thickness for lay in self.layers)
        )

    # --- actuation -----------------------------------------------------------------

    def layer_fields(self, voltage) -> tuple:
        """Field in each layer, ``E3_i = field_per_volt_i V`` [V/m], for a drive ``voltage`` [V]."""
        if self.field_per_volt is None:
            raise ParameterError(
                "field_per_volt",
                None,
                "needed to drive the actuator with a voltage (or pass fields=)",
                "one value per layer [1/m]",
            )
        v = _check_signal("voltage", voltage, "[V]")
        return tuple(f * v for f in self.field_per_volt)

    def _fields(self, voltage, fields) -> tuple:
        if (voltage is None) == (fields is None):
            raise ParameterError(
                "voltage",
                voltage,
                "give exactly one of voltage and fields",
                "voltage [V] or fields [V/m]",
            )
        if voltage is not None:
            return self.layer_fields(voltage)
        if (
            isinstance(fields, str | bytes)
            or not isinstance(fields, Sequence)
            or len(fields) != len(self.layers)
        ):
            raise ParameterError(
                "fields",
                fields,
                "must give one field per layer",
                f"{len(self.layers)} values [V/m]",
            )
        return tuple(_check_signal("fields", f, "[V/m]") for f in fields)

    def free_curvature(self, voltage=None, *, fields=None):
        """Unloaded curvature ``c = −M_p / D`` [1/m], positive toward ``+z``.

        Parameters
        ----------
        voltage : float or array, optional
            Drive voltage [V] (uses ``field_per_volt``).
        fields : sequence of float or array, optional
            Field E3 in each layer [V/m], bottom to top. Give exactly one of
            ``voltage`` and ``fields``.

        Returns
        -------
        float or array
            Curvature [1/m].
        """
        e3 = self._fields(voltage, fields)
        z = self.interfaces
        zn = self.neutral_axis
        mp = 0.0
        for i, (lay, ei) in enumerate(zip(self.layers, self._moduli(), strict=True)):
            strain = lay.d31 * e3[i]
            if self.plate:
                strain = (1.0 + lay.poissons_ratio) * strain
            mp = mp + ei * strain * ((z[i + 1] - zn) ** 2 - (z[i] - zn) ** 2) / 2.0
        return -mp / self.bending_rigidity

    def free_deflection(self, voltage=None, *, fields=None):
        """Unloaded tip deflection ``δ = c L (L/2 + L_e)`` [m], positive toward ``+z``.

        Parameters
        ----------
        voltage : float or array, optional
            Drive voltage [V] (uses ``field_per_volt``).
        fields : sequence of float or array, optional
            Field E3 in each layer [V/m]. Give exactly one of the two.

        Returns
        -------
        float or array
            Tip deflection [m] (at the end of the extension).
        """
        c = self.free_curvature(voltage, fields=fields)
        return c * self.length * (0.5 * self.length + self.extension_length)

    def blocked_force(self, voltage=None, *, fields=None):
        """Tip force that holds the tip at zero deflection, ``F_b = k δ`` [N].

        Parameters
        ----------
        voltage : float or array, optional
            Drive voltage [V] (uses ``field_per_volt``).
        fields : sequence of float or array, optional
            Field E3 in each layer [V/m]. Give exactly one of the two.

        Returns
        -------
        float or array
            Blocked force [N], same sign as the free deflection.
        """
        return self.stiffness * self.free_deflection(voltage, fields=fields)

    def energy(self, voltage=None, *, fields=None):
        """Actuator output energy ``½ F_b δ`` [J] (area under the force–deflection line).

        Parameters
        ----------
        voltage : float or array, optional
            Drive voltage [V] (uses ``field_per_volt``).
        fields : sequence of float or array, optional
            Field E3 in each layer [V/m]. Give exactly one of the two.

        Returns
        -------
        float or array
            Energy [J].
        """
        d = self.free_deflection(voltage, fields=fields)
        return 0.5 * self.stiffness * d * d

    def energy_density(self, voltage=None, *, fields=None):
        """Mass-specific energy ``½ F_b δ / m`` [J/kg], ``m`` = :attr:`mass` (active length).

        Parameters
        ----------
        voltage : float or array, optional
            Drive voltage [V] (uses ``field_per_volt``).
        fields : sequence of float or array, optional
            Field E3 in each layer [V/m]. Give exactly one of the two.

        Returns
        -------
        float or array
            Energy density [J/kg]. Needs every layer's density.
        """
        return self.energy(voltage, fields=fields) / self.mass
