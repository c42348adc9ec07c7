"""Estimators of H50 and sigma: agreement with statsmodels, recovery and interval coverage on a
latent normal threshold model, Dixon-Mood's formulas, and the identification messages."""

import math

import numpy as np
import pytest
import statsmodels.api as sm

from criteria.campaign.designs import Bruceton
from criteria.campaign.estimators import NotIdentified, dixon_mood, fit

MU, SIGMA = 0.4, 0.08  # log10 of the height [m]: H50 = 2.51 m


def thresholds(rng, n, mu=MU, sigma=SIGMA):
    """Each sample's threshold level: go when the shot's level is at or above it."""
    return rng.normal(mu, sigma, n)


def grid_shots(rng, per_level=10, ks=(-1.5, -0.9, -0.3, 0.3, 0.9, 1.5)):
    x = np.repeat(MU + SIGMA * np.array(ks), per_level)
    return x, x >= thresholds(rng, len(x))


def bruceton_shots(rng, n, d, x0=MU + 0.13):
    design, levels, goes = Bruceton(x0, d), [], []
    for t in thresholds(rng, n):
        x = design.next_level(levels, goes)
        levels.append(x)
        goes.append(bool(x >= t))
    return np.array(levels), np.array(goes)


@pytest.mark.parametrize("link", ["probit", "logit"])
def test_mle_agrees_with_statsmodels_binomial_glm(link):
    rng = np.random.default_rng(11)
    x, y = grid_shots(rng)
    f = fit(x, y, link)
    family = sm.families.Binomial(link=sm.families.links.Probit() if link == "probit"
                                  else sm.families.links.Logit())
    glm = sm.GLM(y.astype(float), sm.add_constant(x), family=family).fit(tol=1e-14)
    a, b = glm.params
    assert f.mu == pytest.approx(-a / b, abs=1e-6)
    assert f.sigma == pytest.approx(1.0 / b, rel=1e-6)
    assert f.loglik == pytest.approx(glm.llf, abs=1e-8)
    # the Fisher standard error of mu by the delta method from statsmodels' covariance of (a, b)
    cov = glm.cov_params()
    grad = np.array([-1.0 / b, a / b**2])
    assert f.se_mu == pytest.approx(math.sqrt(grad @ cov @ grad), rel=1e-5)


def test_recovery_and_coverage_of_the_95_percent_intervals_on_a_grid():
    """200 grid campaigns of 60 shots from a known normal threshold: the estimates centre on
    the truth and each 95 % interval covers it in 90-99 % of the campaigns."""
    rng = np.random.default_rng(2024)
    mus, sigmas = [], []
    cover = {"wald_mu": 0, "lr_mu": 0, "wald_sigma": 0, "lr_sigma": 0}
    n_rep = 200
    for _ in range(n_rep):
        f = fit(*grid_shots(rng))
        mus.append(f.mu)
        sigmas.append(f.sigma)
        for name, truth in (("wald_mu", MU), ("lr_mu", MU), ("wald_sigma", SIGMA),
                            ("lr_sigma", SIGMA)):
            lo, hi = getattr(f, name)
            cover[name] += (lo is None or lo <= truth) and (hi is None or truth <= hi)
    assert abs(np.mean(mus) - MU) < 0.1 * SIGMA  # se of the mean ~ 0.015 sigma
    assert abs(np.median(sigmas) / SIGMA - 1.0) < 0.1
    for name, count in cover.items():
        assert 0.90 <= count / n_rep <= 0.99, (name, count)


def test_recovery_from_bruceton_campaigns_and_lr_mu_coverage():
    """100 Bruceton campaigns of 40 shots, d = sigma: a few stay on two levels with ties only
    (no overlap: sigma not identified, as in a real test); the others recover mu and their LR
    intervals cover it near the stated 95 % (sequential data: asymptotic intervals)."""
    rng = np.random.default_rng(7)
    mus, covered, unidentified = [], 0, 0
    for _ in range(100):
        try:
            f = fit(*bruceton_shots(rng, 40, SIGMA))
        except NotIdentified:
            unidentified += 1
            continue
        mus.append(f.mu)
        lo, hi = f.lr_mu
        covered += (lo is None or lo <= MU) and (hi is None or MU <= hi)
    assert unidentified <= 10
    assert abs(np.mean(mus) - MU) < 0.1 * SIGMA
    assert 0.88 <= covered / len(mus) <= 1.0


def test_lr_interval_agrees_with_wald_for_a_large_sample_and_is_wider_for_a_small_one():
    rng = np.random.default_rng(5)
    big = fit(*grid_shots(rng, per_level=200))
    assert big.lr_mu[0] == pytest.approx(big.wald_mu[0], abs=0.05 * big.se_mu)
    assert big.lr_mu[1] == pytest.approx(big.wald_mu[1], abs=0.05 * big.se_mu)
    # the profile deviance at an LR end is the chi-square quantile (checked by brute force)
    x, y = grid_shots(rng, per_level=3)
    small = fit(x, y)
    mu_lo = small.lr_mu[0]
    best = max(fit_at(x, y, mu_lo, s) for s in np.geomspace(1e-3, 1.0, 4000))
    assert 2.0 * (small.loglik - best) == pytest.approx(3.841458820694124, abs=2e-3)


def fit_at(x, y, mu, sigma):
    from scipy.special import log_ndtr
    z = (x - mu) / sigma
    return float(np.sum(np.where(y, log_ndtr(z), log_ndtr(-z))))


def test_no_overlap_gives_the_identification_message():
    x = np.log10([1.0, 1.2, 1.5, 2.0, 2.5])
    y = np.array([False, False, True, True, True])
    with pytest.raises(NotIdentified, match="no overlap between go and no-go") as err:
        fit(x, y)
    assert "highest no-go at h = 1.2 m, lowest go at h = 1.5 m" in str(err.value)
    assert len(str(err.value).splitlines()) == 1
    with pytest.raises(NotIdentified, match="no overlap"):
        fit(np.log10([1.0, 1.5, 1.5]), np.array([False, False, True]))  # a tie is no overlap
    with pytest.raises(NotIdentified, match="all 3 shots were go"):
        fit(x[:3], np.ones(3, bool))
    with pytest.raises(NotIdentified, match="slope <= 0"):
        fit(np.log10([1.0, 1.5, 2.0, 2.5]), np.array([True, True, False, False]))


def test_an_open_lr_end_is_none():
    """One overlapping pair: sigma -> infinity keeps the likelihood within the chi-square
    threshold, so the upper end of sigma's interval is open."""
    x = np.log10([1.0, 1.2, 1.4, 1.6])
    y = np.array([False, True, False, True])
    f = fit(x, y)
    assert f.lr_sigma[1] is None and f.lr_sigma[0] is not None


def test_dixon_mood_on_a_hand_worked_series():
    """Ten shots, d = 0.1 from 0.5: goes at 0.5 (3) and 0.6 (2), no-goes at 0.4 (3) and 0.5
    (2).  A tie, so the goes are analysed: y0 = 0.5, n = (3, 2), N = 5, A = 2, B = 2,
    M = (5 * 2 - 2^2) / 5^2 = 0.24, mu = 0.5 + 0.1 (2/5 - 1/2) = 0.49,
    sigma = 1.620 * 0.1 * (0.24 + 0.029) = 0.043578 (M < 0.3: flagged)."""
    levels = [0.5, 0.4, 0.5, 0.6, 0.5, 0.4, 0.5, 0.4, 0.5, 0.6]
    goes = [True, False, False, True, True, False, True, False, False, True]
    dm = dixon_mood(levels, goes, 0.1)
    assert (dm.event, dm.N, dm.A, dm.B) == ("go", 5, 2, 2)
    assert dm.M == pytest.approx(0.24) and dm.mu == pytest.approx(0.49)
    assert dm.sigma == pytest.approx(0.043578) and not dm.sigma_valid
    # one more go at 0.4 makes the no-goes the rarer event: y0 = 0.4, n = (3, 2), A = 2,
    # mu = 0.4 + 0.1 (2/5 + 1/2) = 0.49
    more = dixon_mood(levels + [0.4], goes + [True], 0.1)
    assert (more.event, more.y0, more.N, more.A) == ("no-go", 0.4, 5, 2)
    assert more.mu == pytest.approx(0.49)


def test_dixon_mood_on_a_published_staircase():
    """A published worked example: the up-and-down series of Gorla et al. (2017, Int. J. Appl.
    Eng. Res. 12(21) 11306-11322, Table 9: single-tooth bending failure of gear steel 951, load
    step d = 1 kN), as transcribed in the vignette of the R package upndown (A. P. Oron,
    "Up-and-Down Basics", CRAN): loads 35 + (1, 0, 1, 2, 3, 4, 3, 2, 3, 2, 1, 0, 1, 2, 1) kN,
    a failure ("go") where the next load is lower, and the last a failure.

    Two published answers.  Gorla et al. report 36.63 kN from Dixon-Mood on the failures
    (8 failures, y0 = 36, n = (3, 2, 2, 1): A = 9, mu = 36 + 9/8 - 1/2 = 36.625).  The
    vignette prints 36.78571 from the package's dixonmood(), 'the formula as provided in the
    original article' on the rarer event, the 7 survivals (y0 = 35, n = (2, 2, 2, 1): A = 9,
    mu = 35 + 9/7 + 1/2)."""
    loads = 35.0 + np.array([1, 0, 1, 2, 3, 4, 3, 2, 3, 2, 1, 0, 1, 2, 1], dtype=float)
    failed = np.append(np.diff(loads) < 0.0, True)
    assert int(failed.sum()) == 8
    rarer = dixon_mood(loads, failed, 1.0)
    assert (rarer.event, rarer.y0, rarer.N, rarer.A, rarer.B) == ("no-go", 35.0, 7, 9, 19)
    assert round(rarer.mu, 5) == 36.78571
    gorla = dixon_mood(loads, failed, 1.0, event="go")
    assert (gorla.y0, gorla.N, gorla.A, gorla.B) == (36.0, 8, 9, 19)
    assert gorla.mu == pytest.approx(36.625, abs=1e-12)  # published to two decimals: 36.63
    # sigma = 1.620 d (M + 0.029), M = (8 * 19 - 81) / 64 = 71/64 (no published value)
    assert gorla.sigma == pytest.approx(1.620 * (71 / 64 + 0.029), rel=1e-12)
    with pytest.raises(ValueError, match="event"):
        dixon_mood(loads, failed, 1.0, event="fail")


def test_dixon_mood_approaches_the_truth_on_long_bruceton_series():
    """Dixon & Mood's large-sample approximation with d = sigma: over 20 series of 300 shots the
    mean estimate of mu lies within 0.06 sigma of the truth and of sigma within 12 %."""
    rng = np.random.default_rng(1948)
    est = [dixon_mood(*bruceton_shots(rng, 300, SIGMA), SIGMA) for _ in range(20)]
    assert abs(np.mean([e.mu for e in est]) - MU) < 0.06 * SIGMA
    assert np.mean([e.sigma for e in est]) == pytest.approx(SIGMA, rel=0.12)
    assert all(e.sigma_valid for e in est)
