"""Identify an aircraft's dynamic modes from a logged manoeuvre.

The method is the flight-test engineers' one (Klein & Morelli, *Aircraft System
Identification*): an output-error fit of a low-order linear model to the manoeuvre, with the
pilot's inputs as inputs (:mod:`sortie.analysis.control_inputs`: a surface position where no
control system moves it, the pilot command where one does; or, asked for, the surface
positions of the bare airframe), started from an eigensystem-realization (ERA) estimate,
with standard errors that hold two parts: the Cramér–Rao bound (corrected for coloured
residuals) for the noise, and a bound on the bias a model-structure error as large as the
residual's non-white part can cause.

- ERA gives the starting poles from free-response data on two windows: the fast modes from a
  short window after the input at the logged rate, the slow modes from the whole record
  decimated.
- The output-error fit is a variable-projection least-squares problem: the model is in modal
  form, so for given poles every output is linear in its residues, feed-through, bias and
  initial-condition terms; those are solved exactly and only the poles are iterated.
- The linear model is simulated with a first-order hold on the measured input (exact for
  piecewise-linear surface motion, as JSBSim's rate-limited actuators give).

Only the trace is needed: any aircraft, simulated or flown, logged with JSBSim property names
(``time_s``, ``aero/alpha-deg``, ``velocities/q-rad_sec``, ...).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace

import numpy as np
import pandas as pd
from scipy import linalg, optimize, signal
from threadpoolctl import threadpool_limits

from sortie.analysis.control_inputs import PILOT, Feedback, axis_moved, select_inputs
from sortie.analysis.equilibrium_check import EquilibriumCheck, check_equilibrium
from sortie.analysis.mode_names import ModeName
from sortie.analysis.model_adequacy import POOR_FIT_FRACTION, UNFIT_FRACTION, ResidualTests, residual_tests
from sortie.analysis.numerics_guard import describe_guarded, guarded_numerics
from sortie.errors import AnalysisError
from sortie.io import json_complex
from sortie.trace import TIME_COLUMN, signal_values

# Each axis's inputs and outputs: quantity -> the unit it is fitted in (sortie.trace's names:
# angles and rates in radians, the airspeed in ft/s).
LONGITUDINAL = {"inputs": {"elevator": "rad"},
                "outputs": {"alpha": "rad", "q": "rad_sec", "theta": "rad", "airspeed": "fps"},
                "modes": ((ModeName.SHORT_PERIOD, "complex"), (ModeName.PHUGOID, "complex"))}
LATERAL = {"inputs": {"aileron": "rad", "rudder": "rad"},
           "outputs": {"beta": "rad", "p": "rad_sec", "r": "rad_sec", "phi": "rad"},
           "modes": ((ModeName.DUTCH_ROLL, "complex"), (ModeName.ROLL, "real"), (ModeName.SPIRAL, "real"))}
INPUT_MOVED_RAD = 1e-5  # a surface (or a normalised command) that moves less than this is not an input
FAST_WINDOW_S = 20.0
MIN_FREE_SAMPLES = 50
SLOW_SAMPLE_HZ = 2.0
# A mode counts as excited when its contribution stands well above the noise and its pole is
# determined: a slot fitted to noise alone scored 21 with a 7 % uncertainty on omega_n and
# 42 % on zeta; the real modes of the shipped scenarios score thousands at < 0.1 %.
EXCITED_ABOVE = 15.0  # mode contribution [residual standard deviations, root-sum-square]
MAX_RELATIVE_STD = 0.05
RESIDUAL_LAGS = 200  # autocorrelation lags used to correct the Cramér–Rao bounds
# a residual counts as holding model error where its variance exceeds its white part
# (var(diff r)/2) by more than this many sampling errors (white noise: about 1/sqrt(N) each)
NON_WHITE_SIGNIFICANCE = 5.0
WEIGHTINGS = ("residual", "signal")  # the output weightings of the fit: identify_axis
DEPENDENT_BELOW = 1e-10  # basis directions this far below the largest singular value are dependences, dropped
COARSE_STEP = 0.2  # the first pass of the fit samples the fastest starting pole at |lambda| dt <= this
# A mode whose numbers move more than this when one output is left out of the fit depends on
# the chosen outputs: the shipped cases move by at most 1.5 % in omega_n or lambda and 0.01 in zeta.
OUTPUT_SET_RELATIVE = 0.05
OUTPUT_SET_ZETA = 0.05
# a residual that follows the input but holds under 1 % of the output's variance (a sweep's fast
# end through an actuator the modal model has no state for: correlation 0.56 on the F-18 chirps,
# whose modes still match the linearization within 1 %) does not flag the fit
SMALL_RESIDUAL_FIT = 0.99
FEEDBACK_DOMINATES = 0.5  # a bare-airframe input moved mostly by feedback (share of its travel) has no independent excitation


@dataclass(frozen=True)
class ModeFit:
    """One identified mode with its standard errors (Cramér–Rao bounds)."""

    name: ModeName
    kind: str  # "complex" | "real"
    eigenvalue_real: float  # [1/s]
    eigenvalue_imag: float  # [rad/s], >= 0
    omega_n_rad_s: float | None = None
    omega_n_std_rad_s: float | None = None
    zeta: float | None = None
    zeta_std: float | None = None
    period_s: float | None = None
    time_constant_s: float | None = None  # stable real mode: -1/lambda
    time_constant_std_s: float | None = None
    time_to_double_s: float | None = None  # unstable real mode: ln 2 / lambda
    time_to_double_std_s: float | None = None
    excited: bool = True
    amplitude: float = 0.0  # root-sum-square contribution to the weighted outputs [residual std]
    flags: tuple[str, ...] = ()  # why the model does not support this mode; a flagged mode has no error bars
    output_set_spread: dict[str, float] = field(default_factory=dict)  # largest change, one output left out
    structure_std: dict[str, float] = field(default_factory=dict)  # the model-structure part of each *_std


@dataclass(frozen=True)
class ModeEstimate:
    """What a trace says about the aircraft's modes, how sure it is, and what it checked."""

    axis: str  # "longitudinal" | "lateral"
    modes: tuple[ModeFit, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    window_s: tuple[float, float]
    sample_rate_hz: float
    residual_rms: dict[str, float]
    fit_fraction: dict[str, float]  # 1 - residual variance / output variance, per output
    diagnostics: tuple[str, ...]
    method: str = "output error (variable projection, first-order hold), started from ERA"
    era_start: tuple[complex, ...] = field(default_factory=tuple)
    input_columns: dict[str, str] = field(default_factory=dict)  # input -> the logged column used
    identifies: str = PILOT  # "pilot": the aircraft as the pilot flies it; "bare-airframe": from the surfaces
    feedback: tuple[Feedback, ...] = ()  # surfaces a control system moves
    residual_tests: ResidualTests | None = None
    equilibrium: EquilibriumCheck | None = None  # where the response ends against its start
    input_start_s: float | None = None  # when the input first moves [s, the trace's time]
    standard_errors: str = ("root-sum-square of the Cramér–Rao bound corrected for coloured residuals (Morelli & "
                            f"Klein, residual autocorrelation to {RESIDUAL_LAGS} lags) and the largest bias a "
                            "model-structure error as large as the residual's non-white part can cause "
                            "(Cauchy-Schwarz on the fit's sensitivity; structure_std), which cannot see an error the "
                            "model absorbs as a pole shift; a mode's change with one output left out is "
                            "output_set_spread")

    def mode(self, name: str) -> ModeFit:
        for mode in self.modes:
            if mode.name == name:
                return mode
        raise KeyError(f"no mode '{name}'; identified: {', '.join(m.name for m in self.modes)}")

    def to_dict(self) -> dict:
        data = asdict(self)
        data["era_start"] = [json_complex(z) for z in self.era_start]
        return data

    def to_pandas(self) -> pd.DataFrame:
        return pd.DataFrame([asdict(m) for m in self.modes]).set_index("name")


def identify_modes(trace: pd.DataFrame, axis: str = "auto", baseline: pd.DataFrame | None = None,
                   inputs: str = PILOT, *, weighting: str = "residual") -> list[ModeEstimate]:
    """Identify the modes a manoeuvre excites.

    Parameters
    ----------
    trace
        :data:`~sortie.trace.TIME_COLUMN` [s] and signals named by JSBSim property (units in the names).
    axis
        "longitudinal", "lateral", or "auto": every axis whose surfaces moved.
    baseline
        A companion trace flown without the input (same time base); its drift from trim is
        subtracted from every signal before fitting.
    inputs
        "pilot" (default): the aircraft as the pilot flies it, control system included;
        "bare-airframe": the airframe alone, from the surface positions (see
        :func:`sortie.analysis.control_inputs.select_inputs`).
    weighting
        The fit's output weights, as for :func:`identify_axis`.

    Raises
    ------
    AnalysisError
        No surface moved, a needed signal is missing, or the trace is too short.
    """
    if TIME_COLUMN not in trace.columns:
        raise AnalysisError(f"trace has no {TIME_COLUMN!r} column")
    if len(trace) < 2:
        raise AnalysisError(f"trace has {len(trace)} samples; expected a sampled response (many samples)")
    if baseline is not None:
        trace = remove_drift(trace, baseline)
    axes = _moved_axes(trace, inputs) if axis == "auto" else [axis]
    if not axes:
        raise AnalysisError("no control surface moved in this trace: nothing excites a mode")
    # one BLAS thread: the matrices are tall and thin, and threads fighting over shared cores
    # made the fit up to ten times slower
    with threadpool_limits(limits=1, user_api="blas"):
        return [_identify_guarded(trace, a, inputs, weighting) for a in axes]


def _identify_guarded(trace, axis, inputs, weighting):
    """:func:`identify_axis` with numpy's floating-point warnings counted into its diagnostics."""
    with guarded_numerics() as seen:
        estimate = identify_axis(trace, axis, inputs, weighting=weighting)
    return replace(estimate, diagnostics=estimate.diagnostics + tuple(describe_guarded(seen)))


def identify_axis(trace: pd.DataFrame, axis: str, inputs: str = PILOT, *, weighting: str = "residual") -> ModeEstimate:
    """Identify the modes of one axis ("longitudinal" or "lateral"); ``inputs`` as for :func:`identify_modes`.

    ``weighting`` (see :data:`WEIGHTINGS`): "residual" (the default, as for runs) weights each output
    by 1 / its residual RMS of the pass before; "signal" by 1 / its own standard deviation, fixed by the
    data, so that the poles the fit converges on (where the model's structure is not exact) do not move
    with the noise level.
    """
    if weighting not in WEIGHTINGS:
        raise AnalysisError(f"weighting {weighting!r}; expected one of {', '.join(WEIGHTINGS)}")
    spec = {"longitudinal": LONGITUDINAL, "lateral": LATERAL}.get(axis)
    if spec is None:
        raise AnalysisError(f"axis {axis!r}; expected 'longitudinal', 'lateral' or 'auto'")
    time_s = trace[TIME_COLUMN].to_numpy(dtype=float)
    dt = float(np.median(np.diff(time_s)))
    if not np.allclose(np.diff(time_s), dt, rtol=1e-6, atol=1e-9):
        raise AnalysisError("trace is not uniformly sampled; resample it onto a fixed time step first")
    if inputs not in ("pilot", "bare-airframe"):
        raise AnalysisError(f"inputs {inputs!r}; expected 'pilot' or 'bare-airframe'")
    outputs = {name: signal_values(trace, name, unit) for name, unit in spec["outputs"].items()}
    _check_finite(axis, {TIME_COLUMN: time_s, **outputs})
    selection = select_inputs(trace, spec["inputs"], {n: v - v[0] for n, v in outputs.items()}, dt, inputs)
    inputs_used = selection.values
    if not inputs_used:
        what = "surfaces" if inputs != PILOT else "surfaces or pilot commands"
        raise AnalysisError(f"{axis}: none of the {what} of {', '.join(spec['inputs'])} moved")
    _check_finite(axis, inputs_used)
    u = np.column_stack(list(inputs_used.values()))
    y = np.column_stack([v - v[0] for v in outputs.values()])

    diagnostics = [f.describe() for f in selection.feedback] + list(selection.notes)
    first_move = int(np.argmax(np.any(np.abs(u) > INPUT_MOVED_RAD, axis=1)))
    # the input's last move: a fed-back surface (bare airframe) creeps on with the states, so
    # motion below a thousandth of its fastest counts as still
    steps = np.abs(np.diff(u, axis=0))
    moving = steps > np.maximum(INPUT_MOVED_RAD * dt, 1e-3 * steps.max(axis=0))
    last_move = len(u) - 1 - int(np.argmax(np.any(moving, axis=1)[::-1]))
    start = max(0, first_move - round(1.0 / dt))  # a second of trim before the input
    diagnostics += _check_trim_before(y[:first_move], y[first_move:], dt, list(outputs))
    diagnostics += _check_input_back(u, first_move, last_move, dt)
    time_s, u, y = time_s[start:] - time_s[start], u[start:], y[start:]
    free_from = last_move - start + 1
    if len(time_s) - free_from < MIN_FREE_SAMPLES:
        raise AnalysisError(f"{axis}: trace too short: {len(time_s) - free_from} samples of response after the "
                            f"input ends, at least {MIN_FREE_SAMPLES} needed")

    kinds = [kind for _, kind in spec["modes"]]
    era = _era_start(y, dt, free_from, kinds, np.any(np.abs(u[-1]) > INPUT_MOVED_RAD))
    poles, cov, weights, residual, jacobian = _fit_output_error(time_s, u, y, dt, kinds, era, weighting=weighting)
    # a mode's contribution is in residual standard deviations, whatever the fit's weights
    modes = _modes(spec["modes"], poles, cov, time_s, u, y, dt, _inverse_rms(residual))
    modes = _flag_duplicates(_named_by_speed(modes))
    left_out = _output_set_poles(time_s, u, y, dt, kinds, poles, weights, jacobian, residual)
    modes = [replace(m, output_set_spread=_spread(m, [p[i] for p in left_out.values()])) for i, m in enumerate(modes)]
    names = tuple(outputs)
    tests = residual_tests(residual, u, names, tuple(inputs_used))
    variance = np.var(y, axis=0)
    explained = {n: 1.0 - np.var(residual[:, j]) / variance[j] for j, n in enumerate(names) if variance[j] > 0}
    common = _common_flags(explained, tests, selection.feedback if inputs != PILOT else (), inputs_used)
    equilibrium = check_equilibrium(trace, axis)
    common += list(equilibrium.reasons)
    diagnostics += list(equilibrium.notes)
    modes = [_flagged(m, era_pole, common, {names[j]: p[i] for j, p in left_out.items()})
             for i, (m, era_pole) in enumerate(zip(modes, era))]
    modes = _flag_stalled(modes, era)
    # the response the modes show in: from the input's start (a sweep's forced response counts)
    free_s = time_s[-1] - time_s[first_move - start]
    diagnostics += _check_durations(modes, free_s)
    modes = [_flag_unresolved(_flag_short_record(m, free_s), dt) for m in modes]
    modes = _flag_structure(modes)
    diagnostics += [f"{m.name}: not excited (contribution {m.amplitude:.1f} residual standard deviations, "
                    f"{EXCITED_ABOVE:g} needed, and a pole known to {100 * MAX_RELATIVE_STD:g} %)"
                    for m in modes if not m.excited]
    poor = [f"{n} {100 * f:.0f} %" for n, f in explained.items() if f < POOR_FIT_FRACTION]
    if poor:
        diagnostics.append(f"poor fit: the linear model explains only {', '.join(poor)} of the response "
                           f"variance: the manoeuvre may be too large for a linear model")
    return ModeEstimate(
        axis=axis,
        modes=tuple(sorted(modes, key=lambda m: [name for name, _ in spec["modes"]].index(m.name))),  # named order
        inputs=tuple(inputs_used),
        outputs=names,
        window_s=(float(trace[TIME_COLUMN].iloc[start]), float(trace[TIME_COLUMN].iloc[-1])),
        sample_rate_hz=1.0 / dt,
        residual_rms={n: float(np.sqrt(np.mean(residual[:, j] ** 2))) for j, n in enumerate(names)},
        fit_fraction={n: float(explained.get(n, float("nan"))) for n in names},
        diagnostics=tuple(diagnostics),
        era_start=tuple(era),
        input_columns=dict(selection.columns),
        identifies=inputs,
        feedback=selection.feedback,
        residual_tests=tests,
        equilibrium=equilibrium,
        input_start_s=float(trace[TIME_COLUMN].iloc[first_move]),
    )


# ----------------------------------------------------------------------------- the model


def _pole_vector(params: np.ndarray, kinds: list[str]) -> list[complex]:
    poles, i = [], 0
    for kind in kinds:
        if kind == "complex":
            poles.append(complex(params[i], abs(params[i + 1])))
            i += 2
        else:
            poles.append(complex(params[i], 0.0))
            i += 1
    return poles


def _params(poles: list[complex], kinds: list[str]) -> np.ndarray:
    values = []
    for pole, kind in zip(poles, kinds):
        values += [pole.real, abs(pole.imag)] if kind == "complex" else [pole.real]
    return np.array(values)


def _basis(params: np.ndarray, kinds: list[str], time_s: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
    """Columns every output is a linear combination of, for the given poles.

    For each mode: its response to each input, then its free response from the start of the
    window; last each input (feed-through) and a constant (bias). A complex mode contributes
    the real and imaginary parts of the first-order response z' = lambda z + u, which span
    the same space as its two real modal states.
    """
    columns = []
    for pole, kind in zip(_pole_vector(params, kinds), kinds):
        lam = pole if kind == "complex" else pole.real
        b, a = _first_order_hold_filter(lam, dt)
        for k in range(u.shape[1]):
            response = signal.lfilter(b, a, u[:, k])
            columns += [response.real, response.imag] if kind == "complex" else [np.real(response)]
        free = np.exp(lam * time_s)
        columns += [free.real, free.imag] if kind == "complex" else [np.real(free)]
    columns += [u[:, k] for k in range(u.shape[1])]
    columns.append(np.ones_like(time_s))
    return np.column_stack(columns)


def _first_order_hold_filter(lam: complex, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation of z' = lam z + u with u linear between samples, as a filter.

    z[k] = e^(lam dt) z[k-1] + (g0 - g1) u[k-1] + g1 u[k], with g0 = (e^(lam dt) - 1)/lam and
    g1 = (e^(lam dt) - 1 - lam dt)/(lam^2 dt), written with expm1 to keep slow poles exact.
    """
    x = lam * dt
    if abs(x) < 1e-8:  # series limits as lam -> 0
        g0, g1 = dt * (1 + x / 2), dt * (0.5 + x / 6)
    else:
        g0 = np.expm1(x) / lam
        g1 = (np.expm1(x) - x) / (lam * x)
    return np.array([g1, g0 - g1]), np.array([1.0, -np.exp(x)])


def _project(basis: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Residual of the least-squares fit of every output column on the basis.

    An orthonormal basis by Cholesky QR applied twice (CholeskyQR2): as accurate as
    Householder QR for the condition numbers met here, and several times faster on tall data.
    Each pass multiplies by the inverse of the small triangular factor (one matrix product)
    rather than solving with the tall matrix as right-hand side.
    """
    q = basis / np.where((norm := np.linalg.norm(basis, axis=0)) > 0, norm, 1.0)
    identity = np.eye(q.shape[1])
    for _ in range(2):
        try:
            r = linalg.cholesky(q.T @ q, lower=False, check_finite=False)
        except linalg.LinAlgError:  # numerically dependent columns: project on the others
            return _project_dependent(q, y)
        q = q @ linalg.solve_triangular(r, identity, lower=False, check_finite=False)
    return y - q @ (q.T @ y)


def _project_dependent(q: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Residual of ``y`` on the span of columns ``q`` some of which depend on the others.

    By SVD, dropping the directions below :data:`DEPENDENT_BELOW` of the largest singular value: an
    exact dependence (two inputs of one shape: a mode's responses to both) sits at 1e-16, where a
    cutoff at machine precision (pivoted QR's) flips the rank from one evaluation to the next and
    makes the residual jump with the poles; rudder_kick.xml with noise: finite-difference
    sensitivities 40-260 times apart at steps 1e-6 and 1e-4, error bars of 1e-6.
    """
    if not np.isfinite(q).all():  # a pole so unstable that its response overflowed: it explains nothing
        return y
    u_, singular, _ = linalg.svd(q, full_matrices=False, check_finite=False)
    span = u_[:, singular > DEPENDENT_BELOW * singular[0]]
    return y - span @ (span.T @ y)


def _inverse_rms(residual: np.ndarray) -> np.ndarray:
    """1 / each output's residual RMS (an exact fit's outputs get the largest finite weight)."""
    rms = np.sqrt(np.mean(residual**2, axis=0))
    return 1.0 / np.where(rms > 0, rms, np.finfo(float).tiny)


def _fit_output_error(time_s, u, y, dt, kinds, start_poles, *, weighting="residual"):
    """Poles minimising the weighted output error, their covariance, weights, residuals and Jacobian.

    Two passes: the first on the record decimated as far as the fastest starting pole allows
    (|lambda| dt <= :data:`COARSE_STEP`), the second on every sample from there. Each output is
    weighted by 1 / its standard deviation in the first pass; with ``weighting="residual"`` by
    1 / its residual RMS from the pass before in the second (and in the covariance), with "signal"
    by 1 / its standard deviation throughout. The covariance is a sandwich, valid for either.
    """
    weights = 1.0 / np.where(np.std(y, axis=0) > 0, np.std(y, axis=0), 1.0)
    params = _params(start_poles, kinds)
    fastest = max(abs(p) for p in start_poles)
    every = max(1, int(COARSE_STEP / (fastest * dt)))

    def weighted_residual(p, time_s=time_s, u=u, y=y, dt=dt):
        return (_project(_basis(p, kinds, time_s, u, dt), y) * weights).ravel()

    passes = ((time_s[::every], u[::every], y[::every], dt * every, 1e-8), (time_s, u, y, dt, 1e-10))
    for t_pass, u_pass, y_pass, dt_pass, tolerance in passes:
        result = optimize.least_squares(weighted_residual, params, method="lm", x_scale="jac",
                                        xtol=tolerance, ftol=tolerance, gtol=tolerance, max_nfev=100 * len(params),
                                        args=(t_pass, u_pass, y_pass, dt_pass))
        params = result.x
        residual = _project(_basis(params, kinds, time_s, u, dt), y)
        if weighting == "residual":
            weights = _inverse_rms(residual)
    jacobian = _jacobian(weighted_residual, params)
    cov = (_cramer_rao(jacobian, residual * weights), _structure_covariance(jacobian, residual * weights))
    return _pole_vector(params, kinds), cov, weights, residual, jacobian


def _jacobian(function, params):
    """Central-difference Jacobian of the weighted residual with respect to the poles."""
    columns = []
    for i, h in enumerate(1e-6 * np.maximum(np.abs(params), 1e-3)):
        up, down = params.copy(), params.copy()
        up[i] += h
        down[i] -= h
        columns.append((function(up) - function(down)) / (2 * h))
    return np.column_stack(columns)


def _cramer_rao(jacobian, weighted_residual):
    """Covariance of the poles, corrected for coloured residuals (Morelli & Klein).

    ``jacobian`` is that of the variable-projection residual, whose covariance for the
    nonlinear parameters equals that of the full problem (Golub & Pereyra). With white
    residuals the correction reduces to the usual (J'J)^-1 sigma^2. The middle term
    sum_(t,s) R(t-s) j_t j_s' (R the residual's autocorrelation up to :data:`RESIDUAL_LAGS`)
    is J' (R * J): each Jacobian column convolved with R.
    """
    n, n_outputs = weighted_residual.shape
    inverse = np.linalg.pinv(jacobian.T @ jacobian)
    j = jacobian.reshape(n, n_outputs, -1)
    lags = min(RESIDUAL_LAGS, n - 1)
    middle = np.zeros_like(inverse)
    for k in range(n_outputs):
        kernel = _autocorrelation(weighted_residual[:, k], lags) * n  # sum_t r_t r_(t+lag), lags 0..L
        kernel = np.r_[kernel[:0:-1], kernel] / n
        smoothed = signal.oaconvolve(j[:, k, :], kernel[:, None], mode="same", axes=0)
        middle += j[:, k, :].T @ smoothed
    covariance = inverse @ middle @ inverse
    return 0.5 * (covariance + covariance.T)


def _structure_covariance(jacobian, weighted_residual):
    """A covariance-shaped bound on the poles' bias from a model-structure error.

    An unmodelled part d of the outputs moves the poles by (J'J)^-1 J' d; for any function of
    the poles with gradient g, Cauchy-Schwarz bounds the change by sqrt(g' (J'J)^-1 g) |d|.
    The part of d the model could absorb is invisible in the residual; |d| is taken as large as
    the residual's non-white part (its variance beyond var(diff r)/2, where that excess is
    significant), which is all of a noise-free simulation's residual and none of white noise.
    So g' C g, with C = (J'J)^-1 |d|^2, is the squared bound, used as a variance.

    The assumption is that the unseen (tangent-space) part of d is no larger than the seen one.
    It fails where a structure error looks like a pole shift: a frequency that follows a slow
    state (the short period's airspeed) is, over the mode's few seconds, another frequency, and
    leaves almost no residual (a synthetic case: bars 0.12x the error; docs/identification.md,
    error bars, with the per-window and estimated-bias variants tried and not kept).
    """
    n = len(weighted_residual)
    variance = np.var(weighted_residual, axis=0)
    white = np.var(np.diff(weighted_residual, axis=0), axis=0) / 2
    excess = np.where(variance - white > NON_WHITE_SIGNIFICANCE * variance / np.sqrt(n), variance - white, 0.0)
    return np.linalg.pinv(jacobian.T @ jacobian) * float(n * np.sum(excess))


def _autocorrelation(x, lags):
    """sum_t x_t x_(t+lag) / n for lag 0..lags, by FFT."""
    n = len(x)
    spectrum = np.fft.rfft(x, 2 * n)
    return np.fft.irfft(spectrum * np.conj(spectrum), 2 * n)[: lags + 1] / n


# ----------------------------------------------------------------------------- ERA start


# Starting poles where ERA finds none of a kind: (kind, the first of its kind = the fast one) -> pole
FALLBACK_STARTS = {("complex", True): complex(-1.0, 2.0), ("complex", False): complex(-0.02, 0.1),
                   ("real", True): complex(-1.0, 0.0), ("real", False): complex(-0.01, 0.0)}
UNMOVED_RELATIVE = 1e-6  # a fitted pole this close to a fallback start was not moved by the data


def _era_start(y, dt, free_from, kinds, ends_off_trim):
    """Starting poles: fast modes from a short window, slow ones from the decimated record.

    The first complex and first real mode of ``kinds`` are the fast ones (short period; Dutch
    roll, roll), the others the slow ones (phugoid; spiral).
    """
    free = y[free_from:]
    if ends_off_trim or len(free) < 20:  # a step: its differenced response is a free decay
        free = np.diff(y[free_from:] if len(free) >= 20 else y, axis=0) / dt
    order = 2 * kinds.count("complex") + kinds.count("real")
    step = max(1, round(1.0 / (SLOW_SAMPLE_HZ * dt)))
    fast = _era_poles(free[: int(FAST_WINDOW_S / dt)], dt, order)
    slow = _era_poles(free[::step], dt * step, order)

    def pick(poles, oscillatory, fastest, fallback):
        # an oscillation's upper pole, or a stable real one (not the lower pole of a pair: its imaginary
        # part is negative, and a roll slot started on the Dutch roll's real part)
        chosen = [p for p in poles if (p.imag > 1e-6 if oscillatory else abs(p.imag) <= 1e-6 and p.real < 0)]
        chosen.sort(key=abs, reverse=fastest)
        return chosen[0] if chosen else fallback

    start, seen = [], {"complex": 0, "real": 0}
    for kind in kinds:
        first = seen[kind] == 0
        seen[kind] += 1
        fallback = FALLBACK_STARTS[(kind, first)]
        pole = pick(fast if first else slow, kind == "complex", first, fallback)
        start.append(complex(pole.real, abs(pole.imag)))
    return start


def _era_poles(data, dt, order):
    """Continuous-time poles of an ERA realisation of free-response data (samples x outputs)."""
    n = len(data)
    if n < 4 * order:
        return []
    rows = min(n // 3, 10 * order)
    cols = n - rows - 1
    hankel = _hankel(data, rows, cols)
    shifted = _hankel(data[1:], rows, cols)
    u_, s, vt = np.linalg.svd(hankel, full_matrices=False)
    order = min(order, int(np.sum(s > s[0] * 1e-12)))
    if order == 0:
        return []
    u1, s1, v1 = u_[:, :order], s[:order], vt[:order].T
    root = np.diag(1.0 / np.sqrt(s1))
    a = root @ u1.T @ shifted @ v1 @ root
    with np.errstate(divide="ignore", invalid="ignore"):
        poles = np.log(linalg.eigvals(a).astype(complex)) / dt
    # poles near the Nyquist frequency are noise, not flight dynamics
    return [p for p in poles if np.isfinite(p) and abs(p) < 0.3 * math.pi / dt]


def _hankel(data, rows, cols):
    """Block Hankel matrix: block row i holds samples i .. i+cols-1 of every output."""
    return np.vstack([data[i:i + cols].T for i in range(rows)])


# ----------------------------------------------------------------------------- results


def _modes(spec_modes, poles, covariances, time_s, u, y, dt, weights):
    """The modes with their standard errors: the noise and the structure parts, root-sum-square.

    Whether a mode is excited (in the data at all) is a question of the noise: its contribution
    and the noise part of its pole's uncertainty; the structure part only widens the error bars.
    """
    noise, structure = covariances
    modes, i = [], 0
    for (name, kind), pole in zip(spec_modes, poles):
        amplitude = _mode_amplitude(poles, [k for _, k in spec_modes], spec_modes.index((name, kind)), time_s, u, y, dt, weights)
        width = 2 if kind == "complex" else 1
        block = slice(i, i + width)
        i += width

        def stds(gradient, block=block):
            """(total, structure, noise) standard errors of the function of the pole with this gradient."""
            noise_std, structure_std = _std(gradient, noise[block, block]), _std(gradient, structure[block, block])
            return math.hypot(noise_std, structure_std), structure_std, noise_std

        if kind == "complex":
            sigma, omega = pole.real, pole.imag
            wn = math.hypot(sigma, omega)
            zeta = -sigma / wn
            wn_std, wn_structure, wn_noise = stds(np.array([sigma / wn, omega / wn]))
            zeta_std, zeta_structure, zeta_noise = stds(np.array([-1.0 / wn + sigma**2 / wn**3, sigma * omega / wn**3]))
            determined = wn_noise < MAX_RELATIVE_STD * wn and zeta_noise < MAX_RELATIVE_STD * abs(zeta) + 0.02
            modes.append(ModeFit(
                name=name, kind=kind, eigenvalue_real=sigma, eigenvalue_imag=omega,
                omega_n_rad_s=wn, omega_n_std_rad_s=wn_std,
                zeta=zeta, zeta_std=zeta_std, period_s=2 * math.pi / omega,
                excited=amplitude > EXCITED_ABOVE and determined, amplitude=amplitude,
                structure_std={"omega_n_rad_s": wn_structure, "zeta": zeta_structure},
            ))
        else:
            lam = pole.real
            std, structure_std, noise_std = stds(np.array([1.0]))
            stable = lam < 0
            scale = (1.0 if stable else math.log(2)) / lam**2  # d(time constant or time to double)/d(lambda)
            modes.append(ModeFit(
                name=name, kind=kind, eigenvalue_real=lam, eigenvalue_imag=0.0,
                time_constant_s=-1.0 / lam if stable else None,
                time_constant_std_s=std * scale if stable else None,
                time_to_double_s=None if stable else math.log(2) / lam,
                time_to_double_std_s=None if stable else std * scale,
                excited=amplitude > EXCITED_ABOVE and noise_std < MAX_RELATIVE_STD * abs(lam), amplitude=amplitude,
                structure_std={"time_constant_s" if stable else "time_to_double_s": structure_std * scale},
            ))
    return modes


def _named_by_speed(modes):
    """The modes with the names of each kind given fastest first (short period before phugoid, roll
    before spiral): a fit can converge with its slots swapped (the c172p at 13 Hz: the short-period
    slot on the 0.25-rad/s phugoid, the phugoid slot on the 6.5-rad/s short period). Only where every
    mode of the kind is excited: a slot fitted to noise says nothing about which mode is which."""
    named = list(modes)
    for kind in ("complex", "real"):
        slots = [i for i, m in enumerate(modes) if m.kind == kind]
        if not all(modes[i].excited for i in slots):
            continue
        by_speed = sorted(slots, key=lambda i: -abs(complex(modes[i].eigenvalue_real, modes[i].eigenvalue_imag)))
        for slot, i in zip(slots, by_speed):
            named[i] = replace(modes[i], name=modes[slot].name)
    return named


def _flag_duplicates(modes):
    """Two slots fitted to one pole: the second mode is not in the data."""
    flagged = list(modes)
    for i, first in enumerate(modes):
        for j in range(i + 1, len(modes)):
            second = modes[j]
            a = complex(first.eigenvalue_real, first.eigenvalue_imag)
            b = complex(second.eigenvalue_real, second.eigenvalue_imag)
            if abs(a - b) < 1e-3 * max(abs(a), abs(b)):
                flagged[j] = replace(second, excited=False)
    return flagged


def _output_set_poles(time_s, u, y, dt, kinds, poles, weights, jacobian, residual):
    """The poles refitted with each output left out in turn.

    Variable projection solves each output's linear terms on its own, so leaving an output out
    only drops its terms from the sum of squares: one Gauss–Newton step from the fit, with the
    fit's own Jacobian, estimates the new poles. Where that step moves a mode beyond the
    output-set tolerances, a full refit started from the fit confirms it.
    """
    n, n_outputs = y.shape
    params = _params(poles, kinds)
    j = jacobian.reshape(n, n_outputs, -1)
    r = residual * weights
    found = {}
    for left in range(n_outputs):
        keep = [k for k in range(n_outputs) if k != left]
        normal = sum(j[:, k, :].T @ j[:, k, :] for k in keep)
        gradient = sum(j[:, k, :].T @ r[:, k] for k in keep)
        step = -np.linalg.lstsq(normal, gradient, rcond=None)[0]
        estimate = _pole_vector(params + step, kinds)
        if not any(_moved_by(m, p) for m, p in zip(_pole_modes(poles, kinds), estimate)):
            found[left] = estimate
            continue
        subset, w = y[:, keep], weights[keep]

        def weighted_residual(p, subset=subset, w=w):
            return (_project(_basis(p, kinds, time_s, u, dt), subset) * w).ravel()

        result = optimize.least_squares(weighted_residual, params, method="lm", x_scale="jac",
                                        xtol=1e-8, ftol=1e-8, max_nfev=20 * len(params))
        found[left] = _pole_vector(result.x, kinds)
    return found


def _pole_modes(poles, kinds):
    """Bare ModeFits of poles (enough for :func:`_moved_by`)."""
    return [ModeFit(name=ModeName.SPIRAL, kind=kind, eigenvalue_real=p.real, eigenvalue_imag=p.imag,
                    omega_n_rad_s=abs(p), zeta=-p.real / abs(p) if abs(p) else 0.0) for p, kind in zip(poles, kinds)]


def _spread(mode, poles):
    """The largest change of the mode's numbers over the refits without one output."""
    if not poles:
        return {}
    if mode.kind == "complex":
        wn = [abs(p) for p in poles]
        zeta = [-p.real / abs(p) for p in poles]
        return {"omega_n_rad_s": max(abs(w - mode.omega_n_rad_s) for w in wn),
                "zeta": max(abs(z - mode.zeta) for z in zeta),
                "eigenvalue_real": max(abs(p.real - mode.eigenvalue_real) for p in poles)}
    return {"eigenvalue_real": max(abs(p.real - mode.eigenvalue_real) for p in poles)}


def _common_flags(explained, tests, feedback, inputs_used):
    """Reasons that hold for every mode of the fit: the model does not describe the data."""
    flags = [f"poor fit: the model explains {100 * f:.1f} % of {n}'s variance (at least {100 * UNFIT_FRACTION:g} % wanted)"
             for n, f in explained.items() if f < UNFIT_FRACTION]
    flags += [f"the residual of {n} follows the input {tests.input_correlation_with[n]} (correlation "
              f"{tests.input_correlation_max[n]:.2f}) and holds {100 * (1 - explained[n]):.1f} % of its variance: "
              f"the model misses a path from that input"
              for n in tests.input_paths_missing() if explained.get(n, 1.0) < SMALL_RESIDUAL_FIT]
    flags += [f"{f.channel} is moved by feedback ({100 * f.share:.0f} % of its travel with its command still): "
              f"as a bare-airframe input it carries no independent excitation" for f in feedback
              if f.channel in inputs_used and f.share > FEEDBACK_DOMINATES]
    return flags


def _flagged(mode, era_pole, common, left_out):
    """The mode with the reasons not to trust it; a flagged mode keeps no standard errors."""
    flags = list(common)
    if _left_at_fallback(mode, era_pole):
        flags.append(f"not identified: the fit left the pole at its fallback starting guess {era_pole:.4g} "
                     f"(ERA found no such mode in the free response, and the data did not move it)")
    if mode.excited and (era_pole.real < 0) != (mode.eigenvalue_real < 0):
        flags.append(f"stability flipped: {'stable' if era_pole.real < 0 else 'unstable'} in the ERA start "
                     f"(real part {era_pole.real:.4g}), {'stable' if mode.eigenvalue_real < 0 else 'unstable'} "
                     f"in the fit ({mode.eigenvalue_real:.4g})")
    for output, pole in left_out.items():
        moved = _moved_by(mode, pole)
        if moved:
            flags.append(f"depends on the outputs: without {output}, {moved}")
            break
    return _with_flags(mode, flags) if flags else mode


def _left_at_fallback(mode, era_pole):
    """Whether the fit left the mode's pole where it started, on a fallback guess (no ERA pole of its kind)."""
    fitted = complex(mode.eigenvalue_real, mode.eigenvalue_imag)
    return era_pole in FALLBACK_STARTS.values() and abs(fitted - era_pole) <= UNMOVED_RELATIVE * abs(era_pole)


def _flag_stalled(modes, era):
    """Every mode, when one left on its fallback start carries a large part of the response: the data
    would have moved a pole they hold, so the fit stalled, and the other poles (and their bars) are
    wherever it stopped. Seen: rudder_kick.xml with sensor noise, its Dutch roll on the fallback
    -1 +- 2j with a contribution of 4947 residual standard deviations, the roll at 1.31 s against 0.77 s
    with a bar of 2e-6 s."""
    stalled = [m.name for m, pole in zip(modes, era) if _left_at_fallback(m, pole) and m.amplitude > EXCITED_ABOVE]
    if not stalled:
        return modes
    reason = (f"the fit stalled: the {', '.join(stalled)} carries a large part of the response (over "
              f"{EXCITED_ABOVE:g} residual standard deviations) yet never left its fallback start, so no pole "
              f"of this fit is where the data put it")
    return [_with_flags(m, [reason]) for m in modes]


def _flag_structure(modes):
    """Flags for a fit whose modes are not the assumed set: an oscillatory slot fitted by a double
    real pole (an overdamped Dutch roll or short period) leaves the real slots' names unreliable;
    a mode not excited is not in the data."""
    collapsed = [m.name for m in modes if m.kind == "complex" and m.eigenvalue_imag < 1e-3 * abs(m.eigenvalue_real)]
    flagged = []
    for mode in modes:
        reasons = []
        if collapsed:
            reasons.append(f"model structure: the {', '.join(collapsed)} came out as a double real pole (overdamped), "
                           f"so this axis does not have the oscillatory and real modes assumed and the names may be swapped")
        if not mode.excited:
            reasons.append(f"not excited (contribution {mode.amplitude:.1f} residual standard deviations, "
                           f"{EXCITED_ABOVE:g} needed, and a pole known to {100 * MAX_RELATIVE_STD:g} %)")
        flagged.append(_with_flags(mode, reasons) if reasons else mode)
    return flagged


def _flag_short_record(mode, free_s):
    """A mode the response from the input's start does not hold two periods or a time constant of is not determined."""
    if mode.period_s and free_s < 2 * mode.period_s:
        reason = (f"not determined: {free_s:.0f} s of response from the input's start, less than two periods "
                  f"({mode.period_s:.0f} s each)")
    elif mode.time_constant_s and free_s < mode.time_constant_s:
        reason = (f"not determined: {free_s:.0f} s of response from the input's start, shorter than the time "
                  f"constant ({mode.time_constant_s:.0f} s)")
    else:
        return mode
    return _with_flags(mode, [reason])


def _flag_unresolved(mode, dt):
    """A mode the sampling cannot resolve: an oscillation beyond the Nyquist frequency cannot be told
    from its alias, a real pole faster than it decays by 96 % within a sample (a fit started on the
    wrong mode can land there: the c172p at 10 Hz, a short period of 120.46 rad/s)."""
    nyquist_rad_s = math.pi / dt
    if mode.kind == "complex" and mode.eigenvalue_imag > nyquist_rad_s:
        what = f"its frequency {mode.eigenvalue_imag:.4g} rad/s lies beyond"
    elif mode.kind == "real" and abs(mode.eigenvalue_real) > nyquist_rad_s:
        what = f"its rate {abs(mode.eigenvalue_real):.4g} 1/s is faster than"
    else:
        return mode
    return _with_flags(mode, [(f"not identified: {what} the Nyquist frequency of the {1 / dt:.4g}-Hz samples "
                              f"({nyquist_rad_s:.4g} rad/s): the sampling cannot resolve it (an alias)")])


def _with_flags(mode, reasons):
    """The mode with more reasons not to trust it, and no error bars."""
    cleared = {f: None for f in ("omega_n_std_rad_s", "zeta_std", "time_constant_std_s", "time_to_double_std_s")}
    return replace(mode, flags=mode.flags + tuple(reasons), structure_std={}, **cleared)


def _moved_by(mode, pole):
    """How a refit pole differs from the mode beyond the output-set tolerances ("" if it does not)."""
    if (pole.real < 0) != (mode.eigenvalue_real < 0):
        return f"the real part is {pole.real:.4g} against {mode.eigenvalue_real:.4g} (stability flips)"
    if mode.kind == "complex":
        wn, zeta = abs(pole), -pole.real / abs(pole)
        if abs(wn - mode.omega_n_rad_s) > OUTPUT_SET_RELATIVE * mode.omega_n_rad_s:
            return f"omega_n {wn:.4g} against {mode.omega_n_rad_s:.4g} rad/s"
        if abs(zeta - mode.zeta) > OUTPUT_SET_ZETA:
            return f"zeta {zeta:.3g} against {mode.zeta:.3g}"
    elif abs(pole.real - mode.eigenvalue_real) > OUTPUT_SET_RELATIVE * abs(mode.eigenvalue_real):
        return f"lambda {pole.real:.4g} against {mode.eigenvalue_real:.4g} 1/s"
    return ""


def _std(gradient, covariance):
    return float(math.sqrt(max(float(gradient @ covariance @ gradient), 0.0)))


def _mode_amplitude(poles, kinds, index, time_s, u, y, dt, weights):
    """Root-sum-square over the record of one mode's share of the weighted outputs.

    In units of the residual standard deviation: a mode fitted to noise alone scores about
    the square root of its number of coefficients (4 to 5 here); a real one, hundreds.
    """
    params = _params(poles, kinds)
    basis = _basis(params, kinds, time_s, u, dt)
    coefficients, *_ = np.linalg.lstsq(basis, y, rcond=None)
    n_inputs = u.shape[1]
    start = 0
    for k, kind in enumerate(kinds):
        width = (2 if kind == "complex" else 1) * (n_inputs + 1)
        if k == index:
            part = basis[:, start:start + width] @ coefficients[start:start + width]
            return float(np.sqrt(np.sum((part * weights) ** 2)))
        start += width
    return 0.0


# ----------------------------------------------------------------------------- checks


def _moved_axes(trace, inputs):
    return [axis for axis, spec in (("longitudinal", LONGITUDINAL), ("lateral", LATERAL))
            if axis_moved(trace, spec["inputs"], inputs)]


def remove_drift(trace: pd.DataFrame, baseline: pd.DataFrame) -> pd.DataFrame:
    """The trace with the baseline companion's drift from its start taken out of every state column
    (commands, ``fcs/``, kept): the response to the inputs alone."""
    if len(baseline) != len(trace) or not np.allclose(baseline[TIME_COLUMN], trace[TIME_COLUMN]):
        raise AnalysisError("baseline trace has another time base than the trace")
    corrected = trace.copy()
    for column in trace.columns:
        if column != TIME_COLUMN and column in baseline.columns and not column.startswith("fcs/"):
            corrected[column] = trace[column] - (baseline[column] - baseline[column].iloc[0])
    return corrected


def _check_finite(axis, signals):
    for name, values in signals.items():
        bad = ~np.isfinite(values)
        if bad.any():
            raise AnalysisError(f"{axis}: signal {name!r}: value {float(values[bad][0])!r} at sample {int(np.argmax(bad))} "
                                f"is not finite; expected finite samples (did the run diverge?)")


def _check_trim_before(y_before, y_after, dt, names):
    """Outputs that drift before the input by more than 1 % of their response to it."""
    if len(y_before) < 2:
        return ["no trim segment before the input: cannot check that the aircraft was in trim"]
    drift = np.ptp(y_before, axis=0)
    response = np.ptp(y_after, axis=0)
    moving = [f"{n} drifted {d:.3g} ({100 * d / r:.1f} % of its response)"
              for n, d, r in zip(names, drift, response) if r > 0 and d > 0.01 * r]
    span = len(y_before) * dt
    return [f"aircraft not in trim before the input: {', '.join(moving)} in {span:.1f} s"] if moving else []


def _check_input_back(u, first_move, last_move, dt):
    notes = []
    if np.any(np.abs(u[-1]) > INPUT_MOVED_RAD):
        notes.append("surface not back at trim at the end (a step or hysteresis): the fit is forced "
                     "input-output, not free decay")
    if last_move >= len(u) - 1 - round(5.0 / dt):
        notes.append("forcing still active within 5 s of the end of the trace")
    return notes


def _check_durations(modes, free_s):
    notes = []
    for mode in modes:
        if mode.period_s and free_s < mode.period_s:
            notes.append(f"{mode.name}: trace too short: {free_s:.0f} s of response from the input's start "
                         f"against a {mode.period_s:.0f}-s period (two periods are wanted)")
        elif mode.period_s and free_s < 2 * mode.period_s:
            notes.append(f"{mode.name}: {free_s / mode.period_s:.1f} periods of response; two are wanted")
        if mode.time_constant_s and free_s < mode.time_constant_s:
            notes.append(f"{mode.name}: trace ({free_s:.0f} s) shorter than the time constant "
                         f"({mode.time_constant_s:.0f} s)")
    return notes
