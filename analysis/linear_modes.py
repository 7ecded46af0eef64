"""Modes of a linear model, named by eigenvector participation, not by sorting magnitudes.

Each eigenvalue's participation factors ``p_ki = |v_ki w_ik|`` (right eigenvector ``v``, left
eigenvector ``w``, normalised so the factors of a mode sum to one) are summed over groups of
states:

========== ==================================== ===============================
group      states                                mode it marks
========== ==================================== ===============================
alpha_q    alpha or w, q                         short period
u_theta    u or vt, theta                        phugoid
h          altitude                              (height mode; part of phugoid)
beta_r     beta or v, r                          Dutch roll
p          p                                     roll subsidence
phi        phi                                   spiral
position   psi, latitude, longitude, x, y        none: kinematic integrators, dropped
other      anything else (engine, actuators)     "other: ..."
========== ==================================== ===============================

Rules: a complex pair dominated by the longitudinal groups is the short period when ``alpha_q``
outweighs ``u_theta + h``, else the phugoid; a lateral complex pair is the Dutch roll when
``beta_r`` outweighs ``p + phi``, else the roll-spiral "lateral phugoid". Among real lateral
roots, the one with the largest ``p`` share (``p`` above ``phi``) is the roll mode (when none has
``p`` above ``phi`` but two or more have ``phi`` above ``p``, as for a slow roll at high angle of
attack, the fastest of those) and, of the rest, the one with the largest ``phi`` share (``phi``
above ``p``) is the spiral. Real roots
dominated by ``alpha_q`` when there is no complex short period are "short period (real)" (the
short period split into two first-order roots). Everything else is ``"other: <dominant states>"``.
A name claimed by two complex pairs goes to the one with the larger share of its group.

Participation factors do not depend on the units (scaling) of the states, so the same model in
degrees or radians gives the same names.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sortie.analysis.linear_model import LinearModel
from sortie.analysis.mode_names import ModeName
from sortie.errors import AnalysisError
from sortie.formatting import format_number
from sortie.io import json_complex

OTHER_PREFIX = "other: "

GROUPS = ("alpha_q", "u_theta", "h", "beta_r", "p", "phi", "position", "other")
LONGITUDINAL_GROUPS = ("alpha_q", "u_theta", "h")
LATERAL_GROUPS = ("beta_r", "p", "phi")

# State names (JSBSim properties, FGLinearization's short names, textbook symbols) -> group.
# Matched case-insensitively.
_NAMES_BY_GROUP = {
    "alpha_q": ("aero/alpha-rad", "aero/alpha-deg", "velocities/w-fps", "velocities/w-aero-fps",
                "velocities/q-rad_sec", "velocities/q-aero-rad_sec", "alpha", "w", "q"),
    "u_theta": ("velocities/vt-fps", "velocities/u-fps", "velocities/u-aero-fps", "velocities/mach",
                "attitude/theta-rad", "attitude/theta-deg", "vt", "u", "v_t", "theta"),
    "h": ("position/h-sl-ft", "position/h-sl-meters", "position/h-agl-ft", "alt", "h", "altitude"),
    "beta_r": ("aero/beta-rad", "aero/beta-deg", "velocities/v-fps", "velocities/v-aero-fps",
               "velocities/r-rad_sec", "velocities/r-aero-rad_sec", "beta", "v", "r"),
    "p": ("velocities/p-rad_sec", "velocities/p-aero-rad_sec", "p"),
    "phi": ("attitude/phi-rad", "attitude/phi-deg", "phi"),
    "position": ("attitude/psi-rad", "attitude/psi-deg", "attitude/heading-true-rad",
                 "position/lat-gc-rad", "position/lat-geod-rad", "position/long-gc-rad",
                 "position/lat-gc-deg", "position/long-gc-deg", "position/distance-from-start-lat-mt",
                 "position/distance-from-start-lon-mt", "psi", "latitude", "longitude", "x", "y",
                 "x_ned", "y_ned"),
}
STATE_GROUPS = {name: group for group, names in _NAMES_BY_GROUP.items() for name in names}

_REAL_TOLERANCE = 1e-12  # |imag| / max(1, |lambda|) below this counts as a real root
_DOMINANT_SHARE = 0.8  # dominant states: the fewest whose shares reach this, at most three
_ORDER = {name: i for i, name in enumerate(ModeName)}


@dataclass(frozen=True)
class Mode:
    """One mode: a complex pair (counted once) or a real root.

    ``eigenvalue`` is the pair's member with positive imaginary part. For complex modes
    ``omega_n_rad_s``, ``zeta`` and the damped ``period_s`` are set; for real ones
    ``time_constant_s`` (stable, ``-1/lambda``) or ``time_to_double_s`` (unstable,
    ``ln 2 / lambda``; for an unstable pair ``ln 2 / Re lambda``).
    """

    name: ModeName | str  # "other: <dominant states>" when no mode fits
    eigenvalue: complex  # [1/s]
    eigenvalues: tuple[complex, ...]
    omega_n_rad_s: float | None
    zeta: float | None
    period_s: float | None
    time_constant_s: float | None
    time_to_double_s: float | None
    participation: dict[str, float]  # state group -> share, sums to 1
    state_participation: dict[str, float]  # state -> share, sums to 1
    dominant_states: tuple[str, ...]

    @property
    def is_complex(self) -> bool:
        return len(self.eigenvalues) == 2

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "eigenvalue": json_complex(self.eigenvalue),
            "eigenvalues": [json_complex(v) for v in self.eigenvalues],
            "omega_n_rad_s": self.omega_n_rad_s,
            "zeta": self.zeta,
            "period_s": self.period_s,
            "time_constant_s": self.time_constant_s,
            "time_to_double_s": self.time_to_double_s,
            "participation": dict(self.participation),
            "state_participation": dict(self.state_participation),
            "dominant_states": list(self.dominant_states),
        }


TABLE_COLUMNS = ("mode", "eigenvalue [1/s]", "ωn [rad/s]", "ζ", "period [s]",
                 "time constant / to double [s]", "dominant states")


@dataclass(frozen=True)
class ModeSet:
    """The modes of a linear model, in the order short period, phugoid, Dutch roll, roll, spiral, others."""

    modes: tuple[Mode, ...]
    state_groups: dict[str, str]  # state -> group used
    dropped_states: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()
    condition: dict[str, Any] = field(default_factory=dict)

    def names(self) -> tuple[str, ...]:
        return tuple(m.name for m in self.modes)

    def by_name(self, name: str) -> Mode:
        """The mode called ``name`` (the faster one when a split short period has two roots).

        Raises
        ------
        KeyError
            No mode has that name; the message lists the modes found.
        """
        for mode in self.modes:
            if mode.name == name:
                return mode
        raise KeyError(f"no '{name}' mode; modes found: {', '.join(self.names()) or 'none'}")

    def all_by_name(self, name: str) -> tuple[Mode, ...]:
        """Every mode called ``name`` (possibly none)."""
        return tuple(m for m in self.modes if m.name == name)

    def to_dict(self) -> dict[str, Any]:
        return {
            "modes": [m.to_dict() for m in self.modes],
            "state_groups": dict(self.state_groups),
            "dropped_states": list(self.dropped_states),
            "notes": list(self.notes),
            "condition": self.condition,
        }

    def table(self) -> list[tuple[str, ...]]:
        """Rows of strings, one per mode, in the columns of :data:`TABLE_COLUMNS`."""
        rows = []
        for m in self.modes:
            lam = m.eigenvalue
            eigenvalue = f"{lam.real:.4g} ± {lam.imag:.4g}j" if m.is_complex else f"{lam.real:.4g}"
            if m.time_to_double_s is not None:
                time = f"to double {m.time_to_double_s:.4g}"
            elif m.time_constant_s is not None:
                time = f"{m.time_constant_s:.4g}"
            else:
                time = ""
            dominant = ", ".join(f"{s.rsplit('/', 1)[-1]} {m.state_participation[s]:.0%}" for s in m.dominant_states)
            numbers = (format_number(m.omega_n_rad_s, missing=""), format_number(m.zeta, ".3f", missing=""),
                       format_number(m.period_s, missing=""))
            rows.append((m.name, eigenvalue, *numbers, time, dominant))
        return rows


def mode_numbers(eigenvalue: complex) -> dict[str, float | None]:
    """ωn [rad/s], ζ, damped period [s], time constant [s] and time to double [s] of a root.

    A root with non-zero imaginary part is taken as a complex pair.
    """
    lam = complex(eigenvalue)
    sigma, omega = lam.real, abs(lam.imag)
    numbers: dict[str, float | None] = dict.fromkeys(
        ("omega_n_rad_s", "zeta", "period_s", "time_constant_s", "time_to_double_s"))
    if omega > 0.0:
        numbers["omega_n_rad_s"] = abs(lam)
        numbers["zeta"] = -sigma / abs(lam)
        numbers["period_s"] = 2.0 * math.pi / omega
    elif sigma < 0.0:
        numbers["time_constant_s"] = -1.0 / sigma
    if sigma > 0.0:
        numbers["time_to_double_s"] = math.log(2.0) / sigma
    return numbers


def state_group(name: str, groups: Mapping[str, str] | None = None) -> str:
    """The group of a state name (see the module docstring); ``groups`` overrides."""
    if groups and name in groups:
        return groups[name]
    return STATE_GROUPS.get(name.lower(), STATE_GROUPS.get(name, "other"))


def classify_modes(model: LinearModel, groups: Mapping[str, str] | None = None) -> ModeSet:
    """Name the modes of ``model`` by eigenvector participation.

    Parameters
    ----------
    model
        A linear model whose states are named (JSBSim properties, FGLinearization's names or
        the usual symbols; see :data:`STATE_GROUPS`).
    groups
        State name -> group (one of :data:`GROUPS`) for names the table does not know, or to
        override it.

    Returns
    -------
    ModeSet
        One :class:`Mode` per complex pair and per real root of the system without its
        kinematic (``position`` group) states, which are dropped with a note.

    Raises
    ------
    AnalysisError
        An unknown group name in ``groups``, no state left after dropping the kinematic ones,
        or a defective system matrix.
    """
    if groups:
        bad = {k: v for k, v in groups.items() if v not in GROUPS}
        if bad:
            raise AnalysisError(f"classify_modes: unknown state groups {bad}; valid groups: {', '.join(GROUPS)}")
    state_groups = {name: state_group(name, groups) for name in model.state_names}
    notes: list[str] = []

    dropped = tuple(s for s in model.state_names if state_groups[s] == "position")
    kept = tuple(s for s in model.state_names if s not in dropped)
    if not kept:
        raise AnalysisError("classify_modes: every state is a kinematic (position/heading) state; nothing to classify")
    reduced = model.subsystem(kept) if dropped else model
    if dropped:
        notes.append(_dropped_note(model, dropped, kept))
    unknown = [s for s in kept if state_groups[s] == "other"]
    if unknown:
        notes.append(f"states of no known group (counted as 'other'): {', '.join(unknown)}")

    values, right, left = reduced.eigen()
    raw = []  # (eigenvalue, eigenvalues, state shares, group shares)
    for i, lam in enumerate(values):
        is_complex = abs(lam.imag) > _REAL_TOLERANCE * max(1.0, abs(lam))
        if is_complex and lam.imag < 0:
            continue  # the conjugate of a pair counted once
        factors = np.abs(right[:, i] * left[i, :])
        total = factors.sum()
        shares = factors / total if total > 0 else np.full(len(kept), 1.0 / len(kept))
        by_state = {s: float(x) for s, x in zip(kept, shares)}
        by_group = {g: 0.0 for g in GROUPS if g != "position"}
        for s, x in by_state.items():
            by_group[state_groups[s]] += x
        eigenvalue = complex(lam.real, abs(lam.imag)) if is_complex else complex(lam.real, 0.0)
        pair = (eigenvalue, eigenvalue.conjugate()) if is_complex else (eigenvalue,)
        raw.append((eigenvalue, pair, by_state, by_group))

    names = _assign_names(raw)
    modes = []
    for (eigenvalue, pair, by_state, by_group), name in zip(raw, names):
        dominant = _dominant(by_state)
        if name is None:
            name = OTHER_PREFIX + ", ".join(dominant)
        modes.append(Mode(name=name, eigenvalue=eigenvalue, eigenvalues=pair, **mode_numbers(eigenvalue),
                          participation=by_group, state_participation=by_state, dominant_states=dominant))
    modes.sort(key=lambda m: (_ORDER.get(m.name, len(_ORDER)), -abs(m.eigenvalue)))
    return ModeSet(modes=tuple(modes), state_groups=state_groups, dropped_states=dropped,
                   notes=tuple(notes), condition=dict(model.condition))


def _assign_names(raw) -> list[str | None]:
    """Names for each (eigenvalue, pair, state shares, group shares); None for "other"."""
    names: list[str | None] = [None] * len(raw)
    claims: dict[str, list[tuple[float, int]]] = {}  # complex-mode name -> [(score, index)]
    real_long, real_lat = [], []
    for i, (_, pair, _, g) in enumerate(raw):
        lon = sum(g[k] for k in LONGITUDINAL_GROUPS)
        lat = sum(g[k] for k in LATERAL_GROUPS)
        axis = "lon" if lon > lat and lon > g["other"] else "lat" if lat > g["other"] else None
        if axis is None:
            continue
        if len(pair) == 2:
            if axis == "lon":
                fast, slow = g["alpha_q"], g["u_theta"] + g["h"]
                name, score = (ModeName.SHORT_PERIOD, fast) if fast >= slow else (ModeName.PHUGOID, slow)
            else:
                dutch, roll_spiral = g["beta_r"], g["p"] + g["phi"]
                name, score = ((ModeName.DUTCH_ROLL, dutch) if dutch >= roll_spiral
                               else (ModeName.LATERAL_PHUGOID, roll_spiral))
            claims.setdefault(name, []).append((score, i))
        elif axis == "lon":
            real_long.append(i)
        else:
            real_lat.append(i)
    for name, claimants in claims.items():
        names[max(claimants)[1]] = name

    if ModeName.SHORT_PERIOD not in claims:
        for i in real_long:
            g = raw[i][3]
            if g["alpha_q"] >= g["u_theta"] + g["h"]:
                names[i] = ModeName.SHORT_PERIOD_REAL

    def magnitude(i: int) -> float:
        return abs(raw[i][0])

    roll_candidates = [i for i in real_lat if raw[i][3]["p"] > raw[i][3]["phi"]]
    phi_roots = [i for i in real_lat if raw[i][3]["phi"] > raw[i][3]["p"]]
    if not roll_candidates and len(phi_roots) >= 2:
        # a slow roll subsidence (well under 1 1/s, e.g. a fighter at high alpha) shares phi with
        # the spiral: of the phi-dominated real roots the faster is the roll mode
        roll_candidates = [max(phi_roots, key=magnitude)]
    if roll_candidates and ModeName.ROLL not in claims:
        roll = max(roll_candidates, key=lambda i: (raw[i][3]["p"], magnitude(i)))
        names[roll] = ModeName.ROLL
        real_lat.remove(roll)
    spiral_candidates = [i for i in real_lat if raw[i][3]["phi"] > raw[i][3]["p"]]
    if spiral_candidates:
        spiral = max(spiral_candidates, key=lambda i: (raw[i][3]["phi"], -magnitude(i)))
        names[spiral] = ModeName.SPIRAL
    return names


def _dominant(by_state: Mapping[str, float]) -> tuple[str, ...]:
    ranked = sorted(by_state, key=by_state.get, reverse=True)
    chosen, total = [], 0.0
    for s in ranked[:3]:
        chosen.append(s)
        total += by_state[s]
        if total >= _DOMINANT_SHARE:
            break
    return tuple(chosen)


def _dropped_note(model: LinearModel, dropped: tuple[str, ...], kept: tuple[str, ...]) -> str:
    """Say which kinematic states were dropped and how little that moves the other roots."""
    full = np.linalg.eigvals(model.A)
    reduced = np.linalg.eigvals(model.subsystem(kept).A)
    shift = max((float(np.min(np.abs(full - lam))) for lam in reduced), default=0.0)
    return (f"kinematic states dropped before taking modes: {', '.join(dropped)} (heading and position "
            f"integrators); largest shift of a remaining root by dropping them: {shift:.2g} 1/s")
