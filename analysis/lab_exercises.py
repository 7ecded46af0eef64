"""The lab manual's worked exercises: spring-mass-damper, servomechanism, B747 longitudinal
transfer functions at two static margins.

Source: ACS College of Engineering, Dept. of Aeronautical Engineering, *BAEL606 Flight
Simulation Lab* manual, 2024-25 (OCR text in the project's seeds). What was decoded from which
experiment, and what the manual does not give, is in ``docs/linear-toolkit.md``.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import control
import numpy as np

from sortie.analysis.transfer_functions import (
    InputKind,
    Margins,
    TimeResponse,
    check_polynomials,
    close_loop,
    compute_margins,
    default_duration,
    simulate_response,
)
from sortie.errors import AnalysisError
from sortie.io import json_complex

MANUAL = "ACS College of Engineering, BAEL606 Flight Simulation Lab manual (2024-25)"


def _positive(name: str, value: float, allow_zero: bool = False) -> float:
    value = float(value)
    if not math.isfinite(value) or value < 0 or (value == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise AnalysisError(f"{name} must be a finite number {bound}, got {value}")
    return value


# --- Experiment 4: spring-mass-damper -------------------------------------------------------

@dataclass(frozen=True)
class SpringMassDamperResult:
    """Free, step and ramp responses of M ẍ + B ẋ + K x = F(t) from rest.

    Attributes
    ----------
    mass [kg], stiffness [N/m], damping [N·s/m]
        M, K, B.
    initial_displacement
        x(0) of the free response [m] (ẋ(0) = 0).
    omega_n
        sqrt(K/M) [rad/s].
    zeta
        B/(2 sqrt(K M)) [-].
    damped_frequency
        ωn sqrt(1 − ζ²) [rad/s] (0 if not underdamped).
    time
        Sample times [s].
    free, step, ramp
        Displacement x [m]: free from ``initial_displacement``; F = 1 N from t = 0; F = t [N].
    step_steady_state
        F/K for F = 1 N [m].
    step_peak, step_overshoot_percent
        Peak of the step response [m] and its overshoot over F/K [%].
    ramp_lag
        Steady-state lag of the ramp response behind t/K: B/K² [m per N/s of ramp].
    """

    mass: float
    stiffness: float
    damping: float
    initial_displacement: float
    omega_n: float
    zeta: float
    damped_frequency: float
    time: np.ndarray = field(repr=False)
    free: np.ndarray = field(repr=False)
    step: np.ndarray = field(repr=False)
    ramp: np.ndarray = field(repr=False)
    step_steady_state: float
    step_peak: float
    step_overshoot_percent: float
    ramp_lag: float

    def to_dict(self, history: bool = False) -> dict:
        result = {name: getattr(self, name) for name in (
            "mass", "stiffness", "damping", "initial_displacement", "omega_n", "zeta", "damped_frequency",
            "step_steady_state", "step_peak", "step_overshoot_percent", "ramp_lag")}
        result.update(duration=float(self.time[-1]), n_points=int(self.time.size),
                      free_final=float(self.free[-1]), step_final=float(self.step[-1]),
                      ramp_final=float(self.ramp[-1]), source=f"{MANUAL}, experiment 4")
        if history:
            result.update(time=self.time.tolist(), free=self.free.tolist(), step=self.step.tolist(),
                          ramp=self.ramp.tolist())
        return result


def simulate_spring_mass_damper(mass: float = 2.0, stiffness: float = 2.0, damping: float = 2.0,
                                initial_displacement: float = 1.0, duration: float = 20.0,
                                n_points: int = 2001) -> SpringMassDamperResult:
    """The manual's experiment 4: M = 2 kg, K = 2 N/m, B = 2 N·s/m by default.

    Parameters
    ----------
    mass [kg], stiffness [N/m], damping [N·s/m]
        M > 0, K > 0, B >= 0.
    initial_displacement
        x(0) for the free response [m]; the manual's value is in a lost figure, 1 m is assumed.
    duration
        Simulated time [s].
    n_points
        Number of samples.
    """
    mass = _positive("mass", mass)
    stiffness = _positive("stiffness", stiffness)
    damping = _positive("damping", damping, allow_zero=True)
    if not math.isfinite(initial_displacement):
        raise AnalysisError(f"initial displacement must be finite, got {initial_displacement}")
    den = [mass, damping, stiffness]
    step = simulate_response([1.0], den, InputKind.STEP, duration=duration, n_points=n_points)
    ramp = simulate_response([1.0], den, InputKind.RAMP, duration=duration, n_points=n_points)
    system = control.ss([[0.0, 1.0], [-stiffness / mass, -damping / mass]], [[0.0], [1.0 / mass]], [[1.0, 0.0]], 0.0)
    free = control.initial_response(system, step.time, [initial_displacement, 0.0]).outputs
    omega_n = math.sqrt(stiffness / mass)
    zeta = damping / (2.0 * math.sqrt(stiffness * mass))
    steady = 1.0 / stiffness
    peak = float(np.max(step.output))
    return SpringMassDamperResult(
        mass=mass, stiffness=stiffness, damping=damping, initial_displacement=float(initial_displacement),
        omega_n=omega_n, zeta=zeta, damped_frequency=omega_n * math.sqrt(1 - zeta**2) if zeta < 1 else 0.0,
        time=step.time, free=np.asarray(free, dtype=float).reshape(-1), step=step.output, ramp=ramp.output,
        step_steady_state=steady, step_peak=peak, step_overshoot_percent=max(0.0, 100.0 * (peak - steady) / steady),
        ramp_lag=damping / stiffness**2,
    )


# --- Experiment 5: servomechanism -----------------------------------------------------------

@dataclass(frozen=True)
class ServoResult:
    """Unity-feedback servomechanism G(s) = A·K1·K2 / (s (1 + s T_L)(1 + s T_M)).

    Attributes
    ----------
    amplifier_gain, load_gain, motor_gain
        A (amplifier, V/V), K1 (load: shaft angle signal per torque), K2 (motor: torque per
        volt); only their product, the loop gain, matters [-].
    load_time_constant, motor_time_constant
        T_L, T_M [s].
    parameters_source
        Where the numbers came from (the manual gives none; see the docs).
    open_loop_num, open_loop_den, closed_loop_num, closed_loop_den
        Highest power of s first.
    closed_loop_poles
        [1/s].
    stable
        Closed-loop poles all in the open left half-plane.
    margins
        Of the open loop.
    step
        Closed-loop unit-step response.
    step_info
        python-control's ``step_info`` of the closed loop (overshoot in %, times in s); empty if
        the loop is unstable.
    """

    amplifier_gain: float
    load_gain: float
    motor_gain: float
    load_time_constant: float
    motor_time_constant: float
    parameters_source: str
    open_loop_num: tuple[float, ...]
    open_loop_den: tuple[float, ...]
    closed_loop_num: tuple[float, ...]
    closed_loop_den: tuple[float, ...]
    closed_loop_poles: tuple[complex, ...]
    stable: bool
    margins: Margins
    step: TimeResponse = field(repr=False)
    step_info: dict[str, float] = field(default_factory=dict)

    @property
    def loop_gain(self) -> float:
        return self.amplifier_gain * self.load_gain * self.motor_gain

    def to_dict(self) -> dict:
        return {
            "amplifier_gain": self.amplifier_gain, "load_gain": self.load_gain, "motor_gain": self.motor_gain,
            "loop_gain": self.loop_gain, "load_time_constant": self.load_time_constant,
            "motor_time_constant": self.motor_time_constant, "parameters_source": self.parameters_source,
            "open_loop": {"num": list(self.open_loop_num), "den": list(self.open_loop_den)},
            "closed_loop": {"num": list(self.closed_loop_num), "den": list(self.closed_loop_den)},
            "closed_loop_poles": [json_complex(p) for p in self.closed_loop_poles],
            "stable": self.stable, "margins": self.margins.to_dict(), "step": self.step.to_dict(),
            "step_info": dict(self.step_info), "source": f"{MANUAL}, experiment 5 (structure only)",
        }


SERVO_DEFAULTS_SOURCE = ("unit values (A = K1 = K2 = 1, T_L = T_M = 1 s): the manual gives the block "
                         "structure but no numbers")


def simulate_servo(amplifier_gain: float = 1.0, load_gain: float = 1.0, motor_gain: float = 1.0,
                   load_time_constant: float = 1.0, motor_time_constant: float = 1.0,
                   duration: float | None = None, parameters_source: str | None = None) -> ServoResult:
    """The manual's experiment 5: closed-loop step response and margins of the servo.

    The block structure is the manual's: E = R − C, V = A·E, T/V = K2/(1 + s T_M),
    C/T = (1/s)·K1/(1 + s T_L). The manual prints no parameter values (they were in a lost
    Simulink figure); the defaults are unit values, not the manual's.

    Parameters
    ----------
    amplifier_gain, load_gain, motor_gain
        A, K1, K2 [-], finite and > 0.
    load_time_constant, motor_time_constant
        T_L, T_M [s], >= 0 (0 drops that lag).
    duration
        Simulated time [s]; default from the closed-loop poles.
    parameters_source
        Provenance text stored in the result.
    """
    gains = [_positive(n, v) for n, v in (("amplifier gain", amplifier_gain), ("load gain K1", load_gain),
                                            ("motor gain K2", motor_gain))]
    t_l = _positive("load time constant T_L", load_time_constant, allow_zero=True)
    t_m = _positive("motor time constant T_M", motor_time_constant, allow_zero=True)
    loop_gain = gains[0] * gains[1] * gains[2]
    den = np.polymul(np.polymul([t_l, 1.0], [t_m, 1.0]), [1.0, 0.0])
    num_a, den_a = check_polynomials([loop_gain], den)
    cl_num, cl_den = close_loop(num_a, den_a)
    poles = np.roots(cl_den)
    stable = bool(np.all(poles.real < 0))
    if duration is None:
        duration = default_duration(cl_den) if stable else 20.0
    step = simulate_response(cl_num, cl_den, InputKind.STEP, duration=duration)
    info: dict[str, float] = {}
    if stable:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            raw = control.step_info(control.tf(cl_num, cl_den), timepts=step.time)
        info = {key: float(value) for key, value in raw.items()}
    if parameters_source is None:
        defaults = (amplifier_gain, load_gain, motor_gain, load_time_constant, motor_time_constant) == (1, 1, 1, 1, 1)
        parameters_source = SERVO_DEFAULTS_SOURCE if defaults else "given by the caller"
    return ServoResult(
        amplifier_gain=gains[0], load_gain=gains[1], motor_gain=gains[2], load_time_constant=t_l,
        motor_time_constant=t_m, parameters_source=parameters_source,
        open_loop_num=tuple(num_a.tolist()), open_loop_den=tuple(den_a.tolist()),
        closed_loop_num=tuple(cl_num.tolist()), closed_loop_den=tuple(cl_den.tolist()),
        closed_loop_poles=tuple(complex(p) for p in poles), stable=stable,
        margins=compute_margins(num_a, den_a), step=step, step_info=info,
    )


# --- Experiments 9 and 10: B747 longitudinal transfer functions -----------------------------

@dataclass(frozen=True)
class B747TransferFunction:
    """One of the manual's B747-8 elevator transfer functions (sea level, M = 0.25).

    Attributes
    ----------
    output
        ``"u"`` (forward speed) or ``"theta"`` (pitch attitude).
    static_margin
        Static margin as a fraction of the mean aerodynamic chord [-].
    num, den
        Coefficients, highest power of s first, as printed (see ``source``).
    source
        Experiment and variables of the manual the numbers come from.
    """

    output: str
    static_margin: float
    num: tuple[float, ...]
    den: tuple[float, ...]
    source: str

    @property
    def label(self) -> str:
        symbol = "u" if self.output == "u" else "θ"
        return f"{symbol}/δe, SM = {self.static_margin:g}"

    def to_dict(self) -> dict:
        return {"output": self.output, "static_margin": self.static_margin, "num": list(self.num),
                "den": list(self.den), "source": self.source}


# u/δe: experiment 9 (impulse), variables Au..Du over A..E. θ/δe: experiment 10 (doublet),
# variables Atheta..Ctheta; the manual's listing appends a 0 (Ntheta = [Atheta Btheta Ctheta 0])
# because it builds the doublet response as the impulse response of s·θ/δe -- the transfer
# function itself is the quadratic over the quartic.
B747_TRANSFER_FUNCTIONS: tuple[B747TransferFunction, ...] = (
    B747TransferFunction("u", 0.2211, (0.9710, 0.0903, 1.6882, 10.5012), (1.0, 1.2632, 0.9618, 0.09786, 0.0127),
                         f"{MANUAL}, experiment 9, case 1 (Au, Bu, Cu, Du; A..E)"),
    B747TransferFunction("u", 0.6633, (0.9710, 0.0903, 2.7156, 9.3144), (1.0, 1.2632, 2.0199, 0.2121, 0.0310),
                         f"{MANUAL}, experiment 9, case 2 (Au, Bu, Cu, Du; A..E)"),
    B747TransferFunction("theta", 0.2211, (-0.5602, -0.3867, -0.0440), (1.0, 1.2632, 0.9618, 0.0979, 0.0127),
                         f"{MANUAL}, experiment 10, case 1 (Atheta, Btheta, Ctheta; A..E)"),
    B747TransferFunction("theta", 0.6633, (-0.5602, -0.3498, -0.0395), (1.0, 1.2632, 2.0199, 0.2121, 0.0310),
                         f"{MANUAL}, experiment 10, case 2 (Atheta, Btheta, Ctheta; A..E)"),
)


@dataclass(frozen=True)
class B747Case:
    """Responses of one transfer function: impulse, the manual's ideal doublet, a finite doublet."""

    transfer_function: B747TransferFunction
    impulse: TimeResponse = field(repr=False)
    ideal_doublet: TimeResponse = field(repr=False)
    doublet: TimeResponse = field(repr=False)

    @property
    def responses(self) -> dict[str, TimeResponse]:
        return {"impulse": self.impulse, "ideal-doublet": self.ideal_doublet, "doublet": self.doublet}

    def to_dict(self) -> dict:
        result = self.transfer_function.to_dict()
        result["peak_abs"] = {name: r.peak_abs for name, r in self.responses.items()}
        result["time_of_peak"] = {name: r.time_of_peak for name, r in self.responses.items()}
        result["impulse_weight_at_zero"] = {name: r.impulse_weight_at_zero for name, r in self.responses.items()}
        return result


@dataclass(frozen=True)
class B747Result:
    """The four B747 cases and the manual's static-margin observation.

    Attributes
    ----------
    cases
        u/δe and θ/δe at static margins 0.2211 and 0.6633.
    duration
        Simulated time, the same for every case [s].
    doublet_width
        Width of each pulse of the finite doublet [s].
    speed_response_reduced
        For each input, whether peak |u| at the larger static margin is below that at the
        smaller one (the manual's note to experiment 9).
    """

    cases: tuple[B747Case, ...]
    duration: float
    doublet_width: float
    speed_response_reduced: dict[str, bool]

    def case(self, output: str, static_margin: float) -> B747Case:
        for case in self.cases:
            tf = case.transfer_function
            if tf.output == output and math.isclose(tf.static_margin, static_margin):
                return case
        raise AnalysisError(f"no B747 case {output}/δe at static margin {static_margin}")

    def peak_u(self) -> dict[str, dict[str, float]]:
        """peak |u| by input and static margin."""
        result: dict[str, dict[str, float]] = {}
        for case in self.cases:
            if case.transfer_function.output == "u":
                for name, response in case.responses.items():
                    result.setdefault(name, {})[f"{case.transfer_function.static_margin:g}"] = response.peak_abs
        return result

    def to_dict(self) -> dict:
        return {"duration": self.duration, "doublet_width": self.doublet_width,
                "cases": [c.to_dict() for c in self.cases], "peak_u": self.peak_u(),
                "speed_response_reduced": dict(self.speed_response_reduced)}


def simulate_b747_cases(duration: float | None = None, doublet_width: float = 1.0,
                        n_points: int = 8001) -> B747Result:
    """Impulse, ideal-doublet and finite-doublet responses of the manual's four B747 cases.

    Parameters
    ----------
    duration
        Simulated time [s]; default: long enough for the slowest phugoid to settle (the same
        for every case so the static margins overlay).
    doublet_width
        Width of each pulse of the finite doublet [s].
    n_points
        Samples per response.
    """
    if duration is None:
        duration = max(default_duration(tf.den) for tf in B747_TRANSFER_FUNCTIONS)
    cases = []
    for tf in B747_TRANSFER_FUNCTIONS:
        kwargs = {"duration": duration, "n_points": n_points}
        cases.append(B747Case(
            transfer_function=tf,
            impulse=simulate_response(tf.num, tf.den, InputKind.IMPULSE, **kwargs),
            ideal_doublet=simulate_response(tf.num, tf.den, InputKind.IDEAL_DOUBLET, **kwargs),
            doublet=simulate_response(tf.num, tf.den, InputKind.DOUBLET, doublet_width=doublet_width, **kwargs),
        ))
    result = B747Result(cases=tuple(cases), duration=float(duration), doublet_width=float(doublet_width),
                        speed_response_reduced={})
    reduced = {name: by_sm["0.6633"] < by_sm["0.2211"] for name, by_sm in result.peak_u().items()}
    return B747Result(cases=result.cases, duration=result.duration, doublet_width=result.doublet_width,
                      speed_response_reduced=reduced)
