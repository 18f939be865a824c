"""Spur gear trains from tooth counts and topology.

A train is a set of gears, each on a named shaft, plus the list of meshing
pairs. Gears on one shaft turn together; a mesh between gears ``a`` and ``b``
imposes ``omega_b = -omega_a * N_a / N_b``. Every gear's speed relative to the
input follows by a graph traversal from the input gear; the speeds are carried
as exact fractions so that a loop of meshes that over-constrains the train
("the train locks") is detected exactly.
"""

from __future__ import annotations

import math
import numbers
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from types import MappingProxyType

from wingbeat.errors import DesignError

__all__ = ["Gear", "GearTrain", "Stage"]

MIN_TEETH = 4
_TRAIN_KEYS = ("input", "output", "gears", "meshes", "efficiency_per_mesh")
_GEAR_KEYS = ("name", "teeth", "shaft")


def _gear_problem(name: object, teeth: object, shaft: object) -> tuple | None:
    """First invalid field of a gear as ``(field, value, problem, allowed)``, or None."""
    if not isinstance(name, str) or not name:
        return ("name", name, "gear name must be a non-empty string", "e.g. 'motor_spur'")
    if isinstance(teeth, bool) or not isinstance(teeth, numbers.Integral):
        return ("teeth", teeth, "tooth count must be an integer", f"an integer >= {MIN_TEETH}")
    if teeth < MIN_TEETH:
        return ("teeth", teeth, "too few teeth", f"an integer >= {MIN_TEETH}")
    if not isinstance(shaft, str) or not shaft:
        return ("shaft", shaft, "shaft name must be a non-empty string", "e.g. 'crank'")
    return None


@dataclass(frozen=True)
class Gear:
    """A spur gear.

    Parameters
    ----------
    name : str
        Unique gear name.
    teeth : int
        Tooth count [-], an integer >= 4.
    shaft : str
        Name of the shaft the gear is fixed to; gears on one shaft turn together.

    Raises
    ------
    DesignError
        If a field is invalid (key ``gears[<name>].<field>``).
    """

    name: str
    teeth: int
    shaft: str

    def __post_init__(self) -> None:
        bad = _gear_problem(self.name, self.teeth, self.shaft)
        if bad is not None:
            fld, value, problem, allowed = bad
            raise DesignError(f"gears[{self.name!r}].{fld}", value, problem, allowed)
        object.__setattr__(self, "teeth", int(self.teeth))


@dataclass(frozen=True)
class Stage:
    """Operating point of one shaft of a gear train.

    Attributes
    ----------
    shaft : str
        Shaft name.
    gears : tuple of str
        Gears fixed to the shaft.
    speed : float
        Signed angular velocity [rad/s] (same sign as the input = same sense).
    torque : float
        Torque carried by the shaft [N m], ``power / speed`` (same sign as ``speed``).
        For an idler this is the torque at each of its meshes; its axle carries none.
    power : float
        Power transmitted through the shaft [W], input power times ``efficiency``.
    efficiency : float
        Cumulative efficiency from the input to this shaft [-].
    """

    shaft: str
    gears: tuple[str, ...]
    speed: float
    torque: float
    power: float
    efficiency: float


@dataclass(frozen=True)
class GearTrain:
    """A spur gear train: gears, meshes, input and output gear.

    Parameters
    ----------
    gears : tuple of Gear
        All gears of the train (unique names).
    meshes : tuple of (str, str)
        Pairs of meshing gear names. The two gears must be on different shafts.
    input : str
        Name of the driven (input) gear, e.g. the motor pinion.
    output : str
        Name of the output gear, e.g. the crank gear.
    efficiency_per_mesh : float, optional
        Power efficiency of each mesh [-], in (0, 1]. Default 1 (ideal).

    Attributes
    ----------
    speed_ratios : Mapping[str, float]
        Signed angular velocity of every gear divided by the input's [-].
    ratio : float
        Overall reduction ``N_g = |omega_input / omega_output|`` [-], > 0.
    direction : int
        +1 if the output turns in the same sense as the input, -1 if reversed.
    idlers : frozenset of str
        Gears alone on their shaft that mesh with exactly two gears (neither the
        input nor the output). They reverse the sense but not the ratio magnitude.

    Raises
    ------
    DesignError
        For duplicate gear names, unknown gears in meshes or as input/output, a gear
        meshing with itself or with a gear on its own shaft, duplicate meshes, a gear
        not driven by the input, a loop of meshes that forces a gear to two speeds
        (the train locks), or an efficiency outside (0, 1]. Keys are rooted at
        ``gear_train`` (e.g. ``gear_train.meshes[2]``).
    """

    gears: tuple[Gear, ...]
    meshes: tuple[tuple[str, str], ...]
    input: str
    output: str
    efficiency_per_mesh: float = 1.0
    speed_ratios: Mapping[str, float] = field(init=False, repr=False, compare=False)
    ratio: float = field(init=False, repr=False, compare=False)
    direction: int = field(init=False, repr=False, compare=False)
    idlers: frozenset[str] = field(init=False, repr=False, compare=False)
    _exact: Mapping[str, Fraction] = field(init=False, repr=False, compare=False)
    _mesh_count: Mapping[str, int] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        k = "gear_train"
        gears = tuple(self.gears)
        meshes = tuple(
            tuple(m) if isinstance(m, Sequence) and not isinstance(m, str) else m
            for m in self.meshes
        )
        object.__setattr__(self, "gears", gears)
        object.__setattr__(self, "meshes", meshes)
        by_name: dict[str, Gear] = {}
        for i, g in enumerate(gears):
            if not isinstance(g, Gear):
                raise DesignError(f"{k}.gears[{i}]", g, "not a Gear", "a wingbeat Gear")
            if g.name in by_name:
                raise DesignError(
                    f"{k}.gears[{i}].name", g.name, "duplicate gear name", "unique names"
                )
            by_name[g.name] = g
        if not by_name:
            raise DesignError(f"{k}.gears", gears, "a gear train needs gears", "at least two")
        known = f"one of {sorted(by_name)}"
        for role in ("input", "output"):
            if not isinstance(getattr(self, role), str) or getattr(self, role) not in by_name:
                raise DesignError(f"{k}.{role}", getattr(self, role), "unknown gear", known)
        if self.input == self.output:
            raise DesignError(
                f"{k}.output", self.output, "output is the input gear", "a different gear"
            )
        eta = self.efficiency_per_mesh
        if (
            isinstance(eta, bool)
            or not isinstance(eta, numbers.Real)
            or not math.isfinite(eta)
            or not 0.0 < eta <= 1.0
        ):
            raise DesignError(
                f"{k}.efficiency_per_mesh", eta, "efficiency out of range", "a float in (0, 1]"
            )
        object.__setattr__(self, "efficiency_per_mesh", float(eta))

        # Adjacency: (neighbour, exact speed factor, meshes crossed, key of the link).
        adj: dict[str, list[tuple[str, Fraction, int, str]]] = {n: [] for n in by_name}
        mesh_partners: dict[str, set[str]] = {n: set() for n in by_name}
        for j, m in enumerate(meshes):
            mk = f"{k}.meshes[{j}]"
            if not isinstance(m, tuple) or len(m) != 2 or not all(isinstance(x, str) for x in m):
                raise DesignError(mk, m, "a mesh is a pair of gear names", "[gear_a, gear_b]")
            a, b = m
            for x in m:
                if x not in by_name:
                    raise DesignError(mk, m, f"unknown gear {x!r} in mesh", known)
            if a == b:
                raise DesignError(mk, m, "a gear cannot mesh with itself", "two different gears")
            if by_name[a].shaft == by_name[b].shaft:
                raise DesignError(
                    mk,
                    m,
                    f"gears share shaft {by_name[a].shaft!r}",
                    "meshing gears on different shafts",
                )
            if b in mesh_partners[a]:
                raise DesignError(mk, m, "duplicate mesh", "each pair listed once")
            mesh_partners[a].add(b)
            mesh_partners[b].add(a)
            na, nb = by_name[a].teeth, by_name[b].teeth
            adj[a].append((b, Fraction(-na, nb), 1, mk))
            adj[b].append((a, Fraction(-nb, na), 1, mk))
        on_shaft: dict[str, list[int]] = {}
        for i, g in enumerate(gears):
            on_shaft.setdefault(g.shaft, []).append(i)
        for idx in on_shaft.values():
            for i in idx[1:]:
                first, g = gears[idx[0]].name, gears[i]
                sk = f"{k}.gears[{i}].shaft"
                adj[first].append((g.name, Fraction(1), 0, sk))
                adj[g.name].append((first, Fraction(1), 0, sk))

        # 0-1 BFS from the input: exact speeds, and fewest meshes crossed (power path).
        speed: dict[str, Fraction] = {self.input: Fraction(1)}
        count: dict[str, int] = {self.input: 0}
        queue = deque([self.input])
        while queue:
            n = queue.popleft()
            for nb, factor, cost, lk in adj[n]:
                w = speed[n] * factor
                if nb not in speed:
                    speed[nb] = w
                    count[nb] = count[n] + cost
                    queue.appendleft(nb) if cost == 0 else queue.append(nb)
                    continue
                if speed[nb] != w:
                    raise DesignError(
                        lk,
                        _link_value(lk, meshes, gears),
                        f"train locks: gear {nb!r} would turn at both "
                        f"{float(speed[nb]):.6g} and {float(w):.6g} x input",
                        "a loop of meshes must give every gear one speed",
                    )
                if count[n] + cost < count[nb]:
                    count[nb] = count[n] + cost
                    queue.appendleft(nb) if cost == 0 else queue.append(nb)
        if self.output not in speed:
            raise DesignError(
                f"{k}.output",
                self.output,
                "output is not connected to the input",
                f"a gear reachable from {self.input!r} through meshes and shafts",
            )
        for i, g in enumerate(gears):
            if g.name not in speed:
                raise DesignError(
                    f"{k}.gears[{i}]",
                    g.name,
                    "gear is not driven by the input",
                    "every gear connected to the input",
                )

        out = speed[self.output]
        idlers = frozenset(
            g.name
            for g in gears
            if len(on_shaft[g.shaft]) == 1
            and len(mesh_partners[g.name]) == 2
            and g.name not in (self.input, self.output)
        )
        object.__setattr__(self, "_exact", MappingProxyType(speed))
        object.__setattr__(self, "_mesh_count", MappingProxyType(count))
        object.__setattr__(
            self, "speed_ratios", MappingProxyType({g.name: float(speed[g.name]) for g in gears})
        )
        object.__setattr__(self, "ratio", float(1 / abs(out)))
        object.__setattr__(self, "direction", 1 if out > 0 else -1)
        object.__setattr__(self, "idlers", idlers)

    @property
    def exact_ratio(self) -> Fraction:
        """Overall reduction ``N_g`` as an exact fraction [-]."""
        return 1 / abs(self._exact[self.output])

    def stage_table(self, input_speed: float, input_torque: float) -> tuple[Stage, ...]:
        """Speed, torque and power of every shaft for a given input operating point.

        Power reaching a shaft is the input power times ``efficiency_per_mesh`` to the
        power of the number of meshes on the shortest path from the input; torque is
        that power divided by the shaft speed. With ideal efficiency torque x speed is
        the same on every shaft.

        Parameters
        ----------
        input_speed : float
            Angular velocity of the input gear [rad/s], finite and non-zero.
        input_torque : float
            Torque applied to the input gear [N m], finite.

        Returns
        -------
        tuple of Stage
            One entry per shaft, ordered by number of meshes from the input.
        """
        for nm, v in (("input_speed", input_speed), ("input_torque", input_torque)):
            if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v):
                raise DesignError(nm, v, "must be a finite number", "a finite float")
        if input_speed == 0:
            raise DesignError(
                "input_speed", input_speed, "must be non-zero", "a finite non-zero float [rad/s]"
            )
        p_in = float(input_speed) * float(input_torque)
        shafts: dict[str, list[str]] = {}
        for g in self.gears:
            shafts.setdefault(g.shaft, []).append(g.name)
        rows = []
        for shaft, names in shafts.items():
            n_mesh = min(self._mesh_count[n] for n in names)
            eta = self.efficiency_per_mesh**n_mesh
            w = float(input_speed) * self.speed_ratios[names[0]]
            rows.append((n_mesh, Stage(shaft, tuple(names), w, p_in * eta / w, p_in * eta, eta)))
        return tuple(s for _, s in sorted(rows, key=lambda r: r[0]))

    @classmethod
    def from_dict(cls, d: Mapping, key: str = "gear_train") -> GearTrain:
        """Build a train from a plain mapping (a parsed ``[gear_train]`` TOML table).

        Parameters
        ----------
        d : Mapping
            Keys ``input``, ``output``, ``gears`` (list of tables with ``name``,
            ``teeth``, ``shaft``), ``meshes`` (list of name pairs) and optionally
            ``efficiency_per_mesh``.
        key : str, optional
            Key path of the table, used in error messages.

        Returns
        -------
        GearTrain

        Raises
        ------
        DesignError
            With the full key path, e.g. ``gear_train.gears[2].teeth``, for missing,
            unknown or invalid entries.
        """
        if not isinstance(d, Mapping):
            raise DesignError(key, d, "must be a table", f"keys {list(_TRAIN_KEYS)}")
        for kk in d:
            if kk not in _TRAIN_KEYS:
                raise DesignError(
                    f"{key}.{kk}", d[kk], "unknown key", f"one of {list(_TRAIN_KEYS)}"
                )
        for kk in _TRAIN_KEYS[:4]:
            if kk not in d:
                raise DesignError(f"{key}.{kk}", None, "missing key", "required")
        raw_gears = d["gears"]
        if not isinstance(raw_gears, Sequence) or isinstance(raw_gears, str):
            raise DesignError(
                f"{key}.gears",
                raw_gears,
                "must be a list of gear tables",
                "[{name=..., teeth=..., shaft=...}, ...]",
            )
        gears = []
        for i, g in enumerate(raw_gears):
            gk = f"{key}.gears[{i}]"
            if not isinstance(g, Mapping):
                raise DesignError(gk, g, "must be a table", f"keys {list(_GEAR_KEYS)}")
            for kk in g:
                if kk not in _GEAR_KEYS:
                    raise DesignError(
                        f"{gk}.{kk}", g[kk], "unknown key", f"one of {list(_GEAR_KEYS)}"
                    )
            for kk in _GEAR_KEYS:
                if kk not in g:
                    raise DesignError(f"{gk}.{kk}", None, "missing key", "required")
            bad = _gear_problem(g["name"], g["teeth"], g["shaft"])
            if bad is not None:
                fld, value, problem, allowed = bad
                raise DesignError(f"{gk}.{fld}", value, problem, allowed)
            gears.append(Gear(g["name"], g["teeth"], g["shaft"]))
        raw_meshes = d["meshes"]
        if not isinstance(raw_meshes, Sequence) or isinstance(raw_meshes, str):
            raise DesignError(
                f"{key}.meshes",
                raw_meshes,
                "must be a list of name pairs",
                "[[gear_a, gear_b], ...]",
            )
        meshes = []
        for j, m in enumerate(raw_meshes):
            if not isinstance(m, Sequence) or isinstance(m, str) or len(m) != 2:
                raise DesignError(
                    f"{key}.meshes[{j}]", m, "a mesh is a pair of gear names", "[gear_a, gear_b]"
                )
            meshes.append(tuple(m))
        try:
            return cls(
                tuple(gears),
                tuple(meshes),
                d["input"],
                d["output"],
                d.get("efficiency_per_mesh", 1.0),
            )
        except DesignError as e:
            root = "gear_train"
            k = key + e.key[len(root) :] if e.key.startswith(root) else e.key
            raise DesignError(k, e.value, e.problem, e.allowed) from None


def _link_value(link_key: str, meshes: tuple, gears: tuple) -> object:
    """The design value behind a link key (a mesh pair or a gear's shaft)."""
    idx = int(link_key.rsplit("[", 1)[1].split("]", 1)[0])
    return meshes[idx] if ".meshes[" in link_key else gears[idx].shaft
