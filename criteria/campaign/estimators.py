"""Estimates of H50 and sigma from go/no-go shots (docs/campaign.md, "Estimators").

Scale: every estimate is on the stimulus x = log10(h / 1 m), the usual practice for drop-weight
heights (MIL-STD-1751A, STANAG 4489; Dixon & Mood 1948 used log height).  The response model is

    P(go | x) = F((x - mu) / sigma),   F = Phi (probit) or the logistic function (logit),

i.e. each sample has a threshold log10 height, normal (probit) or logistic (logit) with location
mu and scale sigma; H50 = 10^mu m.  For the logit, sigma is the logistic scale s (the threshold's
standard deviation is s pi / sqrt(3)).

- :func:`fit` : maximum likelihood in the GLM form eta = a + b x (a = -mu / sigma, b = 1 / sigma)
  by Fisher scoring; the log-likelihood is concave in (a, b) for both links, so the maximum is
  unique when it exists.  Intervals (default 95 %): Fisher information (Wald: mu +- z se(mu);
  sigma exp(+- z se(ln sigma)), se from the inverse expected information by the delta method)
  and likelihood ratio (profile: the values where 2 (l_max - l_profile) = chi2_1(0.95) = 3.84,
  Neyer's recommended analysis); an end that the profile never reaches is None (open).
- :func:`dixon_mood` : the Bruceton analysis of Dixon & Mood (1948) on the less frequent event.

The data identify mu and sigma only when the goes and no-goes overlap: the highest no-go lies
above the lowest go.  Otherwise :class:`NotIdentified` carries a one-line message.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import optimize, special

from criteria.energy import STANDARD_GRAVITY
from pbxmat.errors import PbxmatError

LINKS = ("probit", "logit")
_MAX_SCORING_STEPS = 200


class NotIdentified(PbxmatError):
    """The shots cannot identify mu and sigma (a one-line reason)."""


def height_of(x: float | None) -> float | None:
    """h = 10^x [m] of a level x = log10(h / 1 m) (None stays None)."""
    return None if x is None else 10.0 ** x


def velocity_of(x: float | None, g: float = STANDARD_GRAVITY) -> float | None:
    """v = sqrt(2 g h) [m/s] of a level x = log10(h / 1 m) (None stays None)."""
    return None if x is None else math.sqrt(2.0 * g * 10.0 ** x)


def _loglik(link: str, eta: np.ndarray, y: np.ndarray) -> float:
    if link == "probit":
        return float(np.sum(np.where(y, special.log_ndtr(eta), special.log_ndtr(-eta))))
    return float(np.sum(np.where(y, special.log_expit(eta), special.log_expit(-eta))))


def _score_info(link: str, eta: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per shot: d l / d eta and the expected information f^2 / (F (1 - F)), from logarithms
    so that they stay exact far in the tails (the probit's Mills ratios)."""
    if link == "logit":
        p, q = special.expit(eta), special.expit(-eta)
        return np.where(y, q, -p), p * q
    log_f = -0.5 * eta * eta - 0.5 * math.log(2.0 * math.pi)
    log_p, log_q = special.log_ndtr(eta), special.log_ndtr(-eta)
    score = np.where(y, np.exp(log_f - log_p), -np.exp(log_f - log_q))
    return score, np.exp(2.0 * log_f - log_p - log_q)


def _check_identified(x: np.ndarray, y: np.ndarray) -> None:
    n, k = len(y), int(np.sum(y))
    if n == 0:
        raise NotIdentified("no shots to estimate from")
    if k in (0, n):
        what = "go" if k == n else "no-go"
        raise NotIdentified(f"mu and sigma cannot be identified: all {n} shots were {what} "
                            f"(heights {10 ** x.min():.4g} - {10 ** x.max():.4g} m); shoot "
                            f"{'lower' if k == n else 'higher'}")
    top_nogo, low_go = float(x[~y].max()), float(x[y].min())
    if top_nogo <= low_go:
        raise NotIdentified(f"sigma cannot be identified: no overlap between go and no-go "
                            f"(highest no-go at h = {10 ** top_nogo:.4g} m, lowest go at h = "
                            f"{10 ** low_go:.4g} m); more shots between them are needed")


def _scoring(link: str, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, float, np.ndarray]:
    """Maximum-likelihood (a, b) by Fisher scoring with step halving; returns (theta,
    log-likelihood, expected information matrix)."""
    X = np.column_stack([np.ones_like(x), x])
    theta = np.zeros(2)
    ll = _loglik(link, X @ theta, y)
    for _ in range(_MAX_SCORING_STEPS):
        g, w = _score_info(link, X @ theta, y)
        info = X.T @ (w[:, None] * X)
        step = np.linalg.solve(info, X.T @ g)
        for _halving in range(60):
            trial = theta + step
            ll_trial = _loglik(link, X @ trial, y)
            if ll_trial >= ll - 1e-12 * abs(ll):
                break
            step = 0.5 * step
        theta, ll_old, ll = trial, ll, ll_trial
        if np.max(np.abs(step)) <= 1e-12 * (1.0 + np.max(np.abs(theta))) or \
                abs(ll - ll_old) <= 1e-15 * abs(ll):
            break
    _, w = _score_info(link, X @ theta, y)
    return theta, ll, X.T @ (w[:, None] * X)


def _as_arrays(levels: Sequence[float], goes: Sequence[bool]) -> tuple[np.ndarray, np.ndarray]:
    x = np.asarray(levels, dtype=float)
    y = np.asarray(goes, dtype=bool)
    if x.shape != y.shape or x.ndim != 1:
        raise ValueError("levels and goes must be 1-D and of the same length")
    return x, y


def probit_point_estimate(levels: Sequence[float],
                          goes: Sequence[bool]) -> tuple[float, float | None]:
    """The probit MLE (mu, sigma) [log10 m] of overlapping shots; sigma None (and mu the mean
    level) when the fitted slope is not positive (goes on average below the no-goes)."""
    x, y = _as_arrays(levels, goes)
    (a, b), _, _ = _scoring("probit", x, y)
    if b <= 0.0:
        return float(np.mean(x)), None
    return -a / b, 1.0 / b


@dataclass(frozen=True)
class Fit:
    """A maximum-likelihood fit of (mu, sigma) on x = log10(h / 1 m) (the module docstring).

    Attributes
    ----------
    link : str
        "probit" or "logit".
    n : int
        Shots used.
    mu, sigma : float
        Location and scale [log10 m]; H50 = 10^mu m.
    loglik : float
        Maximum log-likelihood.
    se_mu, se_log_sigma : float
        Standard errors of mu [log10 m] and ln sigma [-] from the expected information.
    level : float
        Confidence level of the intervals.
    wald_mu, wald_sigma : (float, float)
        Fisher-information intervals [log10 m].
    lr_mu, lr_sigma : (float or None, float or None)
        Likelihood-ratio (profile) intervals [log10 m]; None marks an end the profile does not
        reach (the data leave it open).
    """

    link: str
    n: int
    mu: float
    sigma: float
    loglik: float
    se_mu: float
    se_log_sigma: float
    level: float
    wald_mu: tuple[float, float]
    wald_sigma: tuple[float, float]
    lr_mu: tuple[float | None, float | None]
    lr_sigma: tuple[float | None, float | None]

    @property
    def H50_m(self) -> float:
        return 10.0 ** self.mu

    def as_summary(self, g: float = STANDARD_GRAVITY) -> dict[str, Any]:
        """JSON-ready: mu and sigma [log10 m], H50 [m], v50 [m/s] and every interval in those
        units (``g`` [m/s^2] converts heights to velocities, v = sqrt(2 g h))."""
        def heights(pair: tuple[float | None, float | None]) -> list[float | None]:
            return [height_of(e) for e in pair]

        def speeds(pair: tuple[float | None, float | None]) -> list[float | None]:
            return [velocity_of(e, g) for e in pair]

        return {
            "link": self.link, "shots": self.n, "confidence_level": self.level,
            "mu_log10_m": self.mu, "sigma_log10_m": self.sigma,
            "H50_m": self.H50_m, "v50_m_s": velocity_of(self.mu, g),
            "loglik": self.loglik, "se_mu_log10_m": self.se_mu,
            "se_ln_sigma": self.se_log_sigma,
            "mu_ci_log10_m": {"fisher": list(self.wald_mu), "likelihood_ratio": list(self.lr_mu)},
            "sigma_ci_log10_m": {"fisher": list(self.wald_sigma),
                                 "likelihood_ratio": list(self.lr_sigma)},
            "H50_ci_m": {"fisher": heights(self.wald_mu),
                         "likelihood_ratio": heights(self.lr_mu)},
            "v50_ci_m_s": {"fisher": speeds(self.wald_mu),
                           "likelihood_ratio": speeds(self.lr_mu)},
        }


def _profile_over_b(link: str, t: np.ndarray, y: np.ndarray, b_max: float) -> float:
    """max over b >= 0 of l(eta = b t) (concave in b): the profile log-likelihood at one mu."""
    def score(b: float) -> float:
        g, _ = _score_info(link, b * t, y)
        return float(np.sum(g * t))

    if score(0.0) <= 0.0:
        return _loglik(link, 0.0 * t, y)
    hi = 1.0 / max(float(np.max(np.abs(t))), 1e-12)
    while score(hi) > 0.0:
        if hi >= b_max:
            return _loglik(link, b_max * t, y)
        hi = min(2.0 * hi, b_max)
    b = optimize.brentq(score, 0.0, hi, xtol=1e-14, rtol=1e-12)
    return _loglik(link, b * t, y)


def _profile_over_a(link: str, x: np.ndarray, y: np.ndarray, b: float) -> float:
    """max over a of l(eta = a + b x): the profile log-likelihood at one sigma = 1 / b."""
    def score(a: float) -> float:
        g, _ = _score_info(link, a + b * x, y)
        return float(np.sum(g))

    lo, hi = -b * float(x.max()) - 40.0, -b * float(x.min()) + 40.0
    a = optimize.brentq(score, lo, hi, xtol=1e-14, rtol=1e-12)
    return _loglik(link, a + b * x, y)


def _crossing(deviance: Callable[[float], float], start: float, step: float, limit: float,
              critical: float) -> float | None:
    """The first point from ``start`` in the direction of ``step`` where ``deviance`` (zero at
    ``start``) reaches ``critical``, or None if it does not within ``limit`` of ``start``."""
    inner, distance, sign = start, abs(step), math.copysign(1.0, step)
    while True:
        outer = start + sign * min(distance, limit)
        if deviance(outer) >= critical:
            lo, hi = sorted((inner, outer))
            return optimize.brentq(lambda u: deviance(u) - critical, lo, hi, xtol=1e-12,
                                   rtol=1e-12)
        if distance >= limit:
            return None
        inner, distance = outer, 2.0 * distance


def fit(levels: Sequence[float], goes: Sequence[bool], link: str = "probit",
        level: float = 0.95) -> Fit:
    """Maximum-likelihood mu and sigma of go/no-go shots with their intervals.

    Parameters
    ----------
    levels : sequence of float
        Each shot's x = log10(h / 1 m).
    goes : sequence of bool
        Each shot's result (True: the tablet ignited).
    link : "probit" or "logit"
    level : float
        Confidence level of the intervals, 0 < level < 1.

    Returns
    -------
    Fit

    Raises
    ------
    NotIdentified
        All shots alike, no overlap between go and no-go, or a fitted slope <= 0.
    """
    if link not in LINKS:
        raise ValueError(f"link = {link!r}: allowed {', '.join(LINKS)}")
    x, y = _as_arrays(levels, goes)
    _check_identified(x, y)
    (a, b), ll, info = _scoring(link, x, y)
    if not b > 0.0:
        raise NotIdentified("sigma cannot be identified: the goes do not lie above the no-goes "
                            "(fitted slope <= 0)")
    mu, sigma = -a / b, 1.0 / b
    cov_ab = np.linalg.inv(info)
    jac = np.array([[-1.0 / b, a / b**2], [0.0, -1.0 / b]])  # d(mu, ln sigma) / d(a, b)
    cov = jac @ cov_ab @ jac.T
    se_mu, se_ls = math.sqrt(cov[0, 0]), math.sqrt(cov[1, 1])
    z = float(special.ndtri(0.5 + 0.5 * level))
    critical = float(special.chdtri(1, 1.0 - level))
    width = float(x.max() - x.min())
    limit = 20.0 * (width + sigma)
    b_max = 1e6 / max(width, sigma)

    def dev_mu(m: float) -> float:
        return 2.0 * (ll - _profile_over_b(link, x - m, y, b_max))

    def dev_log_sigma(ls: float) -> float:
        return 2.0 * (ll - _profile_over_a(link, x, y, math.exp(-ls)))

    step_mu = max(se_mu, 1e-3 * (width + sigma))
    lr_mu = (_crossing(dev_mu, mu, -step_mu, limit, critical),
             _crossing(dev_mu, mu, step_mu, limit, critical))
    ls = math.log(sigma)
    step_ls = min(max(se_ls, 1e-3), 1.0)
    lr_ls = (_crossing(dev_log_sigma, ls, -step_ls, 30.0, critical),
             _crossing(dev_log_sigma, ls, step_ls, 12.0, critical))
    return Fit(link=link, n=len(y), mu=mu, sigma=sigma, loglik=ll, se_mu=se_mu,
               se_log_sigma=se_ls, level=level, wald_mu=(mu - z * se_mu, mu + z * se_mu),
               wald_sigma=(sigma * math.exp(-z * se_ls), sigma * math.exp(z * se_ls)),
               lr_mu=lr_mu,
               lr_sigma=tuple(None if e is None else math.exp(e) for e in lr_ls))


@dataclass(frozen=True)
class DixonMood:
    """The Bruceton analysis of Dixon & Mood (1948) on x = log10(h / 1 m).

    With the less frequent event (goes or no-goes; the goes on a tie; or the event chosen by
    ``dixon_mood(..., event=...)``), levels counted i = 0, 1, ... from the lowest level y0
    where that event occurred, n_i its count at level i, N = sum n_i, A = sum i n_i,
    B = sum i^2 n_i and M = (N B - A^2) / N^2:

        mu = y0 + d (A / N - 1/2)   (goes)     mu = y0 + d (A / N + 1/2)   (no-goes)
        sigma = 1.620 d (M + 0.029),  valid when M > 0.3 (Dixon & Mood's condition).

    Attributes
    ----------
    mu, sigma : float
        Estimates [log10 m].
    d : float
        Step [log10 m].
    event : str
        "go" or "no-go", the event analysed.
    y0 : float
        Its lowest level [log10 m].
    N, A, B : int
        The sums above.
    M : float
        (N B - A^2) / N^2.
    """

    mu: float
    sigma: float
    d: float
    event: str
    y0: float
    N: int
    A: int
    B: int
    M: float

    @property
    def sigma_valid(self) -> bool:
        """Dixon & Mood's condition M > 0.3 for their sigma formula."""
        return self.M > 0.3

    def as_summary(self, g: float = STANDARD_GRAVITY) -> dict[str, Any]:
        return {"mu_log10_m": self.mu, "sigma_log10_m": self.sigma,
                "H50_m": height_of(self.mu), "v50_m_s": velocity_of(self.mu, g),
                "step_log10_m": self.d, "event": self.event, "y0_log10_m": self.y0,
                "N": self.N, "A": self.A, "B": self.B, "M": self.M,
                "sigma_valid": self.sigma_valid}


DIXON_MOOD_EVENTS = ("rarer", "go", "no-go")


def dixon_mood(levels: Sequence[float], goes: Sequence[bool], d: float, *,
               event: str = "rarer") -> DixonMood:
    """Dixon-Mood estimates of an up-and-down series on the levels y0 + i d (see
    :class:`DixonMood`).

    ``event`` is the event analysed: "rarer" (Dixon & Mood's rule: the less frequent one, the
    goes on a tie), or "go" / "no-go" to analyse that one whatever its count (as some
    published analyses do).

    Raises
    ------
    NotIdentified
        If every shot gave the same result.
    ValueError
        If a level is not on the grid of step ``d``, or ``event`` is not one of
        DIXON_MOOD_EVENTS.
    """
    if event not in DIXON_MOOD_EVENTS:
        raise ValueError(f"Dixon-Mood: event = {event!r}; allowed "
                         f"{', '.join(DIXON_MOOD_EVENTS)}")
    x, y = _as_arrays(levels, goes)
    n_go = int(np.sum(y))
    if n_go in (0, len(y)):
        raise NotIdentified("Dixon-Mood: every shot gave the same result; no estimate")
    use_goes = n_go <= len(y) - n_go if event == "rarer" else event == "go"
    chosen = x[y] if use_goes else x[~y]
    y0 = float(chosen.min())
    steps = (chosen - y0) / d
    i = np.rint(steps)
    if np.max(np.abs(steps - i)) > 1e-6:
        raise ValueError(f"Dixon-Mood: the levels are not on a grid of step {d:g}")
    N, A, B = len(i), int(np.sum(i)), int(np.sum(i * i))
    M = (N * B - A * A) / N**2
    mu = y0 + d * (A / N + (-0.5 if use_goes else 0.5))
    return DixonMood(mu=mu, sigma=1.620 * d * (M + 0.029), d=d,
                     event="go" if use_goes else "no-go", y0=y0, N=N, A=A, B=B, M=M)
