"""Equilibrium continuation: trace x(p) with f(x, p) = 0, with stability, folds and Hopf points.

A small pseudo-arclength engine (Keller): tangent predictor, Newton corrector on the extended
system ``[f(x, p); t·(y - y_pred)] = 0`` with a numerical Jacobian (central differences), step
adaptation. Stability at each point comes from the eigenvalues of df/dx. A fold (limit point) is
where the parameter component of the tangent changes sign; a Hopf point is where a complex pair
of eigenvalues crosses the imaginary axis. Both are refined by bisection along the arc.

The engine was written rather than taken from PyPI: ``bice`` (0.4.6, the maintained candidate) is a
framework for discretised PDEs (``Problem``/``Equation`` classes, mesh adaptation) that requires
numpy >= 2.4.2, ``findiff`` and ``numdifftools``; wrapping a 5-state ODE right-hand side in it is
more code than this module. See docs/roll-coupling.md.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from sortie.errors import AnalysisError

RHS = Callable[[np.ndarray, float], np.ndarray]
IMAG_TOL = 1e-8  # an eigenvalue with |Im| below this is real


@dataclass(frozen=True)
class Branch:
    """A traced equilibrium branch.

    Attributes
    ----------
    params
        Parameter at each point, shape (m,).
    states
        Equilibrium state at each point, shape (m, n).
    eigenvalues
        Eigenvalues of df/dx at each point, shape (m, n), complex.
    stable
        All eigenvalues in the open left half-plane, shape (m,).
    folds, hopfs
        Refined special points as (p, x) pairs, in the order met along the arc.
    hopf_frequencies
        Imaginary part [rad/s] of the crossing pair at each Hopf point.
    """

    params: np.ndarray
    states: np.ndarray
    eigenvalues: np.ndarray
    stable: np.ndarray
    folds: list[tuple[float, np.ndarray]] = field(default_factory=list)
    hopfs: list[tuple[float, np.ndarray]] = field(default_factory=list)
    hopf_frequencies: list[float] = field(default_factory=list)
    state_names: tuple[str, ...] = ()
    param_name: str = "p"

    def to_dict(self) -> dict:
        def point(p, x):
            return {"param": float(p), "state": [float(v) for v in x]}

        return {
            "param_name": self.param_name,
            "state_names": list(self.state_names),
            "params": self.params.tolist(),
            "states": self.states.tolist(),
            "eigenvalues_real": self.eigenvalues.real.tolist(),
            "eigenvalues_imag": self.eigenvalues.imag.tolist(),
            "stable": [bool(s) for s in self.stable],
            "folds": [point(p, x) for p, x in self.folds],
            "hopfs": [dict(point(p, x), omega=float(w)) for (p, x), w in zip(self.hopfs, self.hopf_frequencies)],
        }


def jacobian(f: RHS, x: np.ndarray, p: float, rel_step: float = 1e-6) -> np.ndarray:
    """df/dx by central differences, step ``rel_step * (1 + |x_i|)``."""
    x = np.asarray(x, dtype=float)
    columns = []
    for i in range(x.size):
        h = rel_step * (1.0 + abs(x[i]))
        e = np.zeros_like(x)
        e[i] = h
        columns.append((np.asarray(f(x + e, p)) - np.asarray(f(x - e, p))) / (2 * h))
    return np.column_stack(columns)


def _extended_jacobian(f: RHS, y: np.ndarray, rel_step: float) -> np.ndarray:
    """d f / d(x, p), shape (n, n + 1)."""
    g = lambda z: np.asarray(f(z[:-1], float(z[-1])), dtype=float)  # noqa: E731
    columns = []
    for i in range(y.size):
        h = rel_step * (1.0 + abs(y[i]))
        e = np.zeros_like(y)
        e[i] = h
        columns.append((g(y + e) - g(y - e)) / (2 * h))
    return np.column_stack(columns)


def _tangent(J: np.ndarray, previous: np.ndarray) -> np.ndarray:
    """Unit null vector of J oriented along ``previous``."""
    A = np.vstack([J, previous])
    rhs = np.zeros(J.shape[0] + 1)
    rhs[-1] = 1.0
    try:
        t = np.linalg.solve(A, rhs)
    except np.linalg.LinAlgError:
        t = np.linalg.svd(J)[2][-1]
    t /= np.linalg.norm(t)
    return t if t @ previous >= 0 else -t


def correct_equilibrium(f: RHS, x0, p: float, tol: float = 1e-10, max_iter: int = 30,
                        rel_step: float = 1e-7) -> np.ndarray:
    """Newton's method for f(x, p) = 0 at fixed p (damped by halving when the residual grows).

    Raises
    ------
    AnalysisError
        No convergence.
    """
    x = np.array(x0, dtype=float)
    r = np.asarray(f(x, p), dtype=float)
    for _ in range(max_iter):
        if np.linalg.norm(r) < tol:
            return x
        try:
            dx = np.linalg.lstsq(jacobian(f, x, p, rel_step), -r, rcond=None)[0]
        except (np.linalg.LinAlgError, AnalysisError):
            break
        lam = 1.0
        while lam > 1e-4:
            x_new = x + lam * dx
            try:
                r_new = np.asarray(f(x_new, p), dtype=float)
            except AnalysisError:  # e.g. a control beyond its limits: shorten the step
                r_new = np.full_like(r, np.nan)
            if np.all(np.isfinite(r_new)) and np.linalg.norm(r_new) < np.linalg.norm(r) * (1 - 1e-4 * lam) + tol:
                break
            lam /= 2
        x, r = x_new, r_new
    if np.linalg.norm(r) < tol * 100:
        return x
    raise AnalysisError(f"Newton did not converge at parameter {p}: residual {np.linalg.norm(r):.3g}")


def _correct_arclength(f: RHS, y_pred: np.ndarray, t: np.ndarray, tol: float, max_iter: int,
                       rel_step: float) -> tuple[np.ndarray, int] | None:
    try:
        return _correct_arclength_unguarded(f, y_pred, t, tol, max_iter, rel_step)
    except AnalysisError:  # f refused the point (e.g. a control beyond its limits): a failed step
        return None


def _correct_arclength_unguarded(f: RHS, y_pred: np.ndarray, t: np.ndarray, tol: float, max_iter: int,
                                 rel_step: float) -> tuple[np.ndarray, int] | None:
    y = y_pred.copy()
    for k in range(max_iter):
        r = np.asarray(f(y[:-1], float(y[-1])), dtype=float)
        c = float(t @ (y - y_pred))
        if not np.all(np.isfinite(r)):
            return None
        if np.linalg.norm(r) < tol and abs(c) < tol:
            return y, k
        J = _extended_jacobian(f, y, rel_step)
        try:
            dy = np.linalg.solve(np.vstack([J, t]), -np.append(r, c))
        except np.linalg.LinAlgError:
            return None
        y = y + dy
        if not np.all(np.isfinite(y)):
            return None
        if np.linalg.norm(dy) < tol * 1e-2:
            return y, k + 1
    r = np.asarray(f(y[:-1], float(y[-1])), dtype=float)
    return (y, max_iter) if np.linalg.norm(r) < tol * 100 else None


def continue_equilibria(f: RHS, x0, p0: float, p_range: tuple[float, float], step: float = 0.05,
                        max_steps: int = 2000, direction: int = 1, min_step: float = 1e-7,
                        max_step: float | None = None, tol: float = 1e-10, rel_step: float = 1e-6,
                        state_names: tuple[str, ...] = (), param_name: str = "p",
                        refine: bool = True, stop_at_fold: bool = False) -> Branch:
    """Trace the equilibrium branch of x' = f(x, p) through (x0, p0) until p leaves ``p_range``.

    Parameters
    ----------
    f
        Right-hand side, ``f(x, p) -> ndarray`` of the same size as ``x``.
    x0
        Guess of the equilibrium at ``p0`` (corrected by Newton first).
    p0
        Starting parameter.
    p_range
        (low, high): the continuation stops when the parameter leaves it.
    step
        Initial arclength step (in the joint (x, p) norm; adapted between ``min_step`` and ``max_step``).
    max_steps
        Maximum number of continuation steps.
    direction
        +1 starts towards increasing p, -1 towards decreasing p.
    tol
        Newton tolerance on the residual.
    rel_step
        Relative finite-difference step of the Jacobians.
    refine
        Locate folds and Hopf points by bisection along the arc (otherwise the nearest point is kept).
    stop_at_fold
        End the branch at the first fold (the parameter component of the tangent changes sign).

    Raises
    ------
    AnalysisError
        No equilibrium at p0 near x0, or the first step cannot be taken.
    """
    low, high = sorted(p_range)
    max_step = max_step if max_step is not None else 10 * step
    x = correct_equilibrium(f, x0, p0, tol=tol)
    y = np.append(x, p0)
    guess = np.zeros_like(y)
    guess[-1] = 1.0 if direction >= 0 else -1.0
    t = _tangent(_extended_jacobian(f, y, rel_step), guess)
    points, tangents = [y], [t]
    ds = step
    for _ in range(max_steps):
        result = None
        while ds >= min_step:
            result = _correct_arclength(f, y + ds * t, t, tol, 8, rel_step)
            if result is not None and np.linalg.norm(result[0] - y) < 3 * ds:
                break
            result = None
            ds /= 2
        if result is None:
            break
        y_new, iterations = result
        try:
            t_new = _tangent(_extended_jacobian(f, y_new, rel_step), t)
        except AnalysisError:  # f refuses the neighbourhood of this point: the branch ends here
            break
        points.append(y_new)
        tangents.append(t_new)
        folded = np.sign(t_new[-1]) != np.sign(t[-1])
        y, t = y_new, t_new
        if stop_at_fold and folded:
            break
        if iterations <= 3:
            ds = min(ds * 1.5, max_step)
        if not low <= y[-1] <= high:
            break
    if len(points) < 2:
        raise AnalysisError(f"continuation could not leave p = {p0}")
    Y = np.array(points)
    eigs = []
    for k, yy in enumerate(Y):
        try:
            J = jacobian(f, yy[:-1], yy[-1], rel_step)
        except AnalysisError:
            J = np.full((yy.size - 1, yy.size - 1), np.nan)
        if not np.all(np.isfinite(J)):  # f is not smooth or not defined around this point: end here
            Y, tangents = Y[:k], tangents[:k]
            break
        eigs.append(np.linalg.eigvals(J))
    if len(Y) < 2:
        raise AnalysisError(f"continuation from p = {p0}: the Jacobian is not finite")
    eigs = np.array([e[np.lexsort((e.imag, e.real))] for e in eigs])
    stable = np.all(eigs.real < 0, axis=1)
    folds, hopfs, omegas = [], [], []
    for k in range(len(Y) - 1):
        if np.sign(tangents[k][-1]) != np.sign(tangents[k + 1][-1]) and tangents[k][-1] != 0:
            yf = _bisect(f, Y[k], tangents[k], np.linalg.norm(Y[k + 1] - Y[k]),
                         lambda yy, tt: tt[-1], tol, rel_step) if refine else Y[k]
            folds.append((float(yf[-1]), yf[:-1].copy()))
        if _complex_rhp_count(eigs[k]) != _complex_rhp_count(eigs[k + 1]):
            count = lambda yy, tt: _complex_rhp_count(np.linalg.eigvals(jacobian(f, yy[:-1], yy[-1], rel_step))) \
                - _complex_rhp_count(eigs[k]) - 0.5  # noqa: E731
            yh = _bisect(f, Y[k], tangents[k], np.linalg.norm(Y[k + 1] - Y[k]), count, tol, rel_step) \
                if refine else Y[k]
            e = np.linalg.eigvals(jacobian(f, yh[:-1], yh[-1], rel_step))
            crossing = e[np.argmin(np.abs(e.real) + np.where(np.abs(e.imag) > IMAG_TOL, 0.0, np.inf))]
            if np.abs(crossing.imag) > IMAG_TOL:  # a pair meeting on the real axis is no Hopf point
                hopfs.append((float(yh[-1]), yh[:-1].copy()))
                omegas.append(float(abs(crossing.imag)))
    return Branch(params=Y[:, -1], states=Y[:, :-1], eigenvalues=eigs, stable=stable, folds=folds,
                  hopfs=hopfs, hopf_frequencies=omegas, state_names=tuple(state_names), param_name=param_name)


def _complex_rhp_count(eigenvalues: np.ndarray) -> int:
    return int(np.sum((eigenvalues.real > 0) & (np.abs(eigenvalues.imag) > IMAG_TOL)))


def _bisect(f: RHS, y0: np.ndarray, t0: np.ndarray, length: float, test, tol: float, rel_step: float,
            iterations: int = 50) -> np.ndarray:
    """The point along the arc from y0 (tangent t0, within ``length``) where ``test`` changes sign."""
    def point(s):
        result = _correct_arclength(f, y0 + s * t0, t0, tol, 12, rel_step)
        if result is None:
            return None, None
        yy = result[0]
        return yy, _tangent(_extended_jacobian(f, yy, rel_step), t0)

    a, b = 0.0, length * 1.05
    ga = test(y0, t0)
    best = y0
    for _ in range(iterations):
        m = 0.5 * (a + b)
        ym, tm = point(m)
        if ym is None:
            break
        best = ym
        if np.sign(test(ym, tm)) == np.sign(ga):
            a = m
        else:
            b = m
        if b - a < 1e-13 * max(1.0, length):
            break
    return best


def cubic_rhs(c1: float, sign: float = 1.0) -> RHS:
    """The thesis's example x' = sign·(x³ + C1·x + C2) with C2 the parameter (equation 1.9: sign = +1)."""
    return lambda x, c2: sign * (x ** 3 + c1 * x + c2)


def cubic_fold_c2(c1: float) -> tuple[float, float]:
    """Analytic folds of x³ + C1·x + C2 = 0 for C1 < 0: C2 = ∓2(−C1/3)^{3/2} at x = ±sqrt(−C1/3)."""
    if c1 >= 0:
        return ()
    a = (-c1 / 3) ** 1.5
    return (-2 * a, 2 * a)


def trace_cubic_example(c1: float = -3.0, c2_range: tuple[float, float] = (-3.0, 3.0), sign: float = 1.0,
                        step: float = 0.05) -> Branch:
    """The equilibria of the thesis's example for fixed C1, C2 swept over ``c2_range`` (upward)."""
    low, high = c2_range
    x0 = np.real(max(np.roots([1.0, 0.0, c1, low]), key=lambda r: (abs(r.imag) < 1e-9, r.real)))
    return continue_equilibria(cubic_rhs(c1, sign), np.array([x0]), low, (low, high), step=step,
                               max_step=0.1, state_names=("x",), param_name="C2")
