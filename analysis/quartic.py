"""Factor an aircraft's quartic characteristic equation into its modes.

Longitudinal: short period and phugoid (two quadratics). Lateral-directional: Dutch roll (a
quadratic), roll subsidence and spiral (two first-order factors).

The roots are classified by their *kind* first -- complex pairs apart from real roots, with a
tolerance on the imaginary part relative to the root's magnitude -- and only then assigned to
modes. Ordering all four roots by magnitude fails: s⁴ + 102 s³ + 202 s² + 201 s + 100 =
(s + 100)(s + 1)(s² + s + 1) has a real root (the spiral, λ = −1) and a complex pair (the Dutch
roll) of the same magnitude 1.

Conventions: a root is λ [1/s]; a quadratic factor is s² + 2ζωn s + ωn²; a first-order factor is
s − λ, with time constant τ = 1/|λ| [s] (the manual prints 1/λ, negative for a stable mode);
time to half (stable) or to double (unstable) amplitude is ln 2/|σ| [s], σ the real part.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from sortie.analysis.mode_names import ModeName
from sortie.errors import AnalysisError
from sortie.io import json_complex, json_number

#: A root is complex when |Im λ| > tolerance · |λ|: np.roots spreads a double real root into a
#: pair about sqrt(machine epsilon) ~ 1.5e-8 apart, well below this.
IMAGINARY_TOLERANCE = 1e-6


@dataclass(frozen=True)
class SecondOrderMode:
    """A quadratic factor s² + 2ζωn s + ωn² and what it means.

    Attributes
    ----------
    name
        :class:`~sortie.analysis.mode_names.ModeName` ``SHORT_PERIOD``, ``PHUGOID`` or ``DUTCH_ROLL``.
    roots
        The factor's two roots λ [1/s]; a conjugate pair (positive imaginary part first) or, for
        an overdamped mode, two real roots (faster first).
    omega_n
        Natural frequency ωn = sqrt(λ1 λ2) [rad/s].
    zeta
        Damping ratio ζ = −(λ1 + λ2)/(2 ωn) [-]; above 1 for two real roots, negative if unstable.
    oscillatory
        True for a complex pair.
    damped_frequency
        ωd = |Im λ| [rad/s]; 0 for two real roots.
    period
        2π/ωd [s]; infinite for two real roots.
    time_to_half
        ln 2/(ζωn) [s] for a stable mode; infinite otherwise.
    time_to_double
        ln 2/(−ζωn) [s] for an unstable mode; infinite otherwise.
    """

    name: ModeName
    roots: tuple[complex, complex]
    omega_n: float
    zeta: float
    oscillatory: bool
    damped_frequency: float
    period: float
    time_to_half: float
    time_to_double: float

    @classmethod
    def from_roots(cls, name: ModeName, first: complex, second: complex) -> SecondOrderMode:
        product = (first * second).real  # real for a conjugate pair or two real roots
        total = (first + second).real
        if product <= 0.0:
            raise AnalysisError(
                f"{name}: roots {first:.6g} and {second:.6g} (product {product:.6g} <= 0) do not form a "
                "quadratic s² + 2ζωn s + ωn² with real ωn")
        omega_n = math.sqrt(product)
        zeta = -total / (2.0 * omega_n)
        damped = abs(first.imag)
        sigma = total / 2.0  # mean real part, −ζωn
        oscillatory = damped > 0.0
        if oscillatory:
            first, second = complex(first.real, damped), complex(first.real, -damped)
        else:
            first, second = sorted((complex(first.real, 0.0), complex(second.real, 0.0)), key=lambda r: -abs(r))
        return cls(
            name=name, roots=(first, second), omega_n=omega_n, zeta=zeta, oscillatory=oscillatory,
            damped_frequency=damped, period=2.0 * math.pi / damped if oscillatory else math.inf,
            time_to_half=math.log(2.0) / -sigma if sigma < 0.0 else math.inf,
            time_to_double=math.log(2.0) / sigma if sigma > 0.0 else math.inf,
        )

    @property
    def quadratic(self) -> tuple[float, float, float]:
        """Coefficients (1, 2ζωn, ωn²) of the factor, highest power first."""
        return 1.0, 2.0 * self.zeta * self.omega_n, self.omega_n**2

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "roots": [json_complex(r) for r in self.roots],
            "omega_n": self.omega_n,
            "zeta": self.zeta,
            "oscillatory": self.oscillatory,
            "damped_frequency": self.damped_frequency,
            "period": json_number(self.period),
            "time_to_half": json_number(self.time_to_half),
            "time_to_double": json_number(self.time_to_double),
            "quadratic": list(self.quadratic),
        }


@dataclass(frozen=True)
class FirstOrderMode:
    """A first-order factor s − λ.

    Attributes
    ----------
    name
        :class:`~sortie.analysis.mode_names.ModeName` ``ROLL`` or ``SPIRAL``.
    root
        λ [1/s].
    time_constant
        τ = 1/|λ| [s]; infinite for λ = 0.
    stable
        λ < 0.
    time_to_half
        ln 2/(−λ) [s] when stable; infinite otherwise.
    time_to_double
        ln 2/λ [s] when divergent (λ > 0); infinite otherwise.
    """

    name: ModeName
    root: float
    time_constant: float
    stable: bool
    time_to_half: float
    time_to_double: float

    @classmethod
    def from_root(cls, name: ModeName, root: float) -> FirstOrderMode:
        root = float(root)
        return cls(
            name=name, root=root, time_constant=1.0 / abs(root) if root != 0.0 else math.inf,
            stable=root < 0.0,
            time_to_half=math.log(2.0) / -root if root < 0.0 else math.inf,
            time_to_double=math.log(2.0) / root if root > 0.0 else math.inf,
        )

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "root": self.root,
            "time_constant": json_number(self.time_constant),
            "stable": self.stable,
            "time_to_half": json_number(self.time_to_half),
            "time_to_double": json_number(self.time_to_double),
        }


@dataclass(frozen=True)
class LongitudinalModes:
    """A longitudinal quartic factored into short period and phugoid.

    Attributes
    ----------
    coefficients
        The quartic as given, highest power first.
    roots
        Its four roots λ [1/s].
    short_period, phugoid
        The two quadratic factors; the short period is the one with the higher ωn.
    """

    coefficients: tuple[float, ...]
    roots: tuple[complex, ...]
    short_period: SecondOrderMode
    phugoid: SecondOrderMode

    @property
    def modes(self) -> tuple[SecondOrderMode, SecondOrderMode]:
        return self.short_period, self.phugoid

    def to_dict(self) -> dict:
        return {
            "kind": "longitudinal",
            "coefficients": list(self.coefficients),
            "roots": [json_complex(r) for r in self.roots],
            "short_period": self.short_period.to_dict(),
            "phugoid": self.phugoid.to_dict(),
        }


@dataclass(frozen=True)
class LateralModes:
    """A lateral-directional quartic factored into Dutch roll, roll subsidence and spiral.

    Attributes
    ----------
    coefficients
        The quartic as given, highest power first.
    roots
        Its four roots λ [1/s].
    dutch_roll
        The complex pair.
    roll
        The faster real root (larger |λ|).
    spiral
        The slower real root; may be positive (divergent: see ``time_to_double``).
    """

    coefficients: tuple[float, ...]
    roots: tuple[complex, ...]
    dutch_roll: SecondOrderMode
    roll: FirstOrderMode
    spiral: FirstOrderMode

    @property
    def modes(self) -> tuple[SecondOrderMode, FirstOrderMode, FirstOrderMode]:
        return self.dutch_roll, self.roll, self.spiral

    def to_dict(self) -> dict:
        return {
            "kind": "lateral",
            "coefficients": list(self.coefficients),
            "roots": [json_complex(r) for r in self.roots],
            "dutch_roll": self.dutch_roll.to_dict(),
            "roll": self.roll.to_dict(),
            "spiral": self.spiral.to_dict(),
        }


def quartic_roots(coefficients: Sequence[float]) -> np.ndarray:
    """The four roots of a quartic, after checking and normalising the coefficients.

    Parameters
    ----------
    coefficients
        Five real numbers, highest power first; the leading one must be nonzero (it need not
        be 1: the quartic is divided by it).

    Raises
    ------
    AnalysisError
        Not five finite numbers, or a zero leading coefficient.
    """
    try:
        values = np.asarray(coefficients, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise AnalysisError(f"quartic coefficients must be numbers, got {coefficients!r}") from exc
    if values.shape != (5,):
        raise AnalysisError(f"a quartic has 5 coefficients (s⁴ … s⁰), got {values.size}: {values.tolist()}")
    if not np.all(np.isfinite(values)):
        raise AnalysisError(f"quartic coefficients must be finite, got {values.tolist()}")
    if values[0] == 0.0:
        raise AnalysisError(f"the s⁴ coefficient must be nonzero, got {values.tolist()}")
    return np.roots(values / values[0])


def split_roots(roots: Sequence[complex], tolerance: float = IMAGINARY_TOLERANCE
                ) -> tuple[list[tuple[complex, complex]], list[float]]:
    """Separate complex-conjugate pairs from real roots.

    Parameters
    ----------
    roots
        Roots of a real polynomial λ [1/s].
    tolerance
        A root is complex when |Im λ| > ``tolerance`` · |λ| [-].

    Returns
    -------
    pairs, reals
        Pairs ``(λ, conj λ)`` with Im λ > 0, sorted by ωn descending; real roots sorted by |λ|
        descending.
    """
    roots = np.asarray(roots, dtype=np.complex128)
    is_complex = np.abs(roots.imag) > tolerance * np.abs(roots)
    reals = sorted((float(r.real) for r in roots[~is_complex]), key=lambda r: -abs(r))
    upper = [r for r in roots[is_complex] if r.imag > 0]
    lower = [r for r in roots[is_complex] if r.imag < 0]
    if len(upper) != len(lower):
        raise AnalysisError(f"roots {roots.tolist()} do not come in conjugate pairs")
    pairs = []
    for root in upper:  # pair each with its nearest conjugate
        partner = min(lower, key=lambda other: abs(other - np.conj(root)))
        lower.remove(partner)
        mean = complex((root.real + partner.real) / 2, (root.imag - partner.imag) / 2)
        pairs.append((mean, mean.conjugate()))
    pairs.sort(key=lambda pair: -abs(pair[0]))
    return pairs, reals


def _describe(pairs, reals) -> str:
    parts = [f"{len(pairs)} complex pair(s)" + (
        " (" + ", ".join(f"{p[0].real:.6g} ± {p[0].imag:.6g}j" for p in pairs) + ")" if pairs else "")]
    parts.append(f"{len(reals)} real root(s)" + (" (" + ", ".join(f"{r:.6g}" for r in reals) + ")" if reals else ""))
    return " and ".join(parts)


def factor_longitudinal_quartic(coefficients: Sequence[float],
                                tolerance: float = IMAGINARY_TOLERANCE) -> LongitudinalModes:
    """Factor a longitudinal characteristic quartic into short period and phugoid.

    Two complex pairs: the short period is the pair with the higher ωn. One pair and two real
    roots: the two real roots form one mode, overdamped (ζ > 1, computed from the pair's sum and
    product), and the mode with the higher ωn is the short period -- usually the real roots are
    a split short period.

    Parameters
    ----------
    coefficients
        The quartic's five coefficients, highest power first (any nonzero leading coefficient).
    tolerance
        Relative imaginary-part tolerance that separates complex from real roots [-].

    Raises
    ------
    AnalysisError
        The roots do not fit: four real roots (no way to pair them into modes from the quartic
        alone), or the real pair has a zero or negative product (one divergent real root, as in
        a statically unstable airframe), which is not a quadratic mode with real ωn.
    """
    roots = quartic_roots(coefficients)
    pairs, reals = split_roots(roots, tolerance)
    if len(pairs) == 2:
        modes = [SecondOrderMode.from_roots("", *pair) for pair in pairs]
    elif len(pairs) == 1:
        try:
            modes = [SecondOrderMode.from_roots("", *pairs[0]), SecondOrderMode.from_roots("", *reals)]
        except AnalysisError as exc:
            raise AnalysisError(
                f"longitudinal quartic {list(map(float, coefficients))}: found {_describe(pairs, reals)}; "
                f"the real roots are not an overdamped mode ({exc})") from None
    else:
        raise AnalysisError(
            f"longitudinal quartic {list(map(float, coefficients))}: expected two complex pairs (short period "
            f"and phugoid) or one pair and two real roots, found {_describe(pairs, reals)}")
    fast, slow = sorted(modes, key=lambda mode: -mode.omega_n)
    return LongitudinalModes(
        coefficients=tuple(float(c) for c in coefficients),
        roots=tuple(complex(r) for r in roots),
        short_period=SecondOrderMode.from_roots(ModeName.SHORT_PERIOD, *fast.roots),
        phugoid=SecondOrderMode.from_roots(ModeName.PHUGOID, *slow.roots),
    )


def factor_lateral_quartic(coefficients: Sequence[float],
                           tolerance: float = IMAGINARY_TOLERANCE) -> LateralModes:
    """Factor a lateral-directional characteristic quartic into Dutch roll, roll and spiral.

    Parameters
    ----------
    coefficients
        The quartic's five coefficients, highest power first (any nonzero leading coefficient).
    tolerance
        Relative imaginary-part tolerance that separates complex from real roots [-].

    Raises
    ------
    AnalysisError
        The roots are not one complex pair and two real roots: two pairs (roll and spiral
        coupled into a lateral phugoid, or a longitudinal quartic), or four real roots (an
        overdamped Dutch roll cannot be told from roll and spiral by the quartic alone).
    """
    roots = quartic_roots(coefficients)
    pairs, reals = split_roots(roots, tolerance)
    if len(pairs) != 1:
        hint = (" (roll and spiral coupled into a lateral oscillation, or is this a longitudinal quartic?)"
                if len(pairs) == 2 else "")
        raise AnalysisError(
            f"lateral quartic {list(map(float, coefficients))}: expected one complex pair (Dutch roll) and "
            f"two real roots (roll, spiral), found {_describe(pairs, reals)}{hint}")
    roll, spiral = reals  # sorted by |λ| descending: roll subsidence is the faster
    return LateralModes(
        coefficients=tuple(float(c) for c in coefficients),
        roots=tuple(complex(r) for r in roots),
        dutch_roll=SecondOrderMode.from_roots(ModeName.DUTCH_ROLL, *pairs[0]),
        roll=FirstOrderMode.from_root(ModeName.ROLL, roll),
        spiral=FirstOrderMode.from_root(ModeName.SPIRAL, spiral),
    )
