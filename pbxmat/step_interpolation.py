"""States between the internal steps of a CVODE run (docs/model.md section 7.1, "Choice 3 (v4)").

The CVODE integrators of the points and of the hot spots take their internal steps in one
compiled call per span: scikit-sundae's ``CVODE.solve`` over two times runs CVODE's one-step
loop and returns the state at the end of every internal step, the same steps as stepping one
call at a time, without a Python call per step.  CVODE's own interpolation is gone once
``solve`` returns, so the outputs are read off the steps with :func:`between_steps`.

Why the cubic through the step that ends the output's interval and the three steps before it:
CVODE's own interpolant inside a step is the polynomial of its BDF history, through the step's
end and the steps before it; this cubic is of that kind (CVODE's at order 3).  A stencil that
reaches past the interval's end fits, after a long step followed by a very short one (CVODE
resolving a stiff transient), the short step's slope and overshoots: measured on a void shell
at 7 m/s, 4.6 K above every step around it with the centred cubic, while the backward one
stays with the steps.  A Hermite cubic with the right-hand side at the two bracketing steps is
not used: the stiff components (a hot spot's face node, the lagged rates of the points) meet
their quasi-steady value only to the tolerance, and their right-hand side amplifies that
deviation by the stiffness.
"""

from __future__ import annotations

import numpy as np

#: steps the interpolating polynomial passes through (a cubic)
POINTS = 4


def between_steps(t_steps: np.ndarray, y_steps: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The states (n_t, n) at the times ``t`` (n_t,) [s] inside [t_steps[0], t_steps[-1]],
    from the states ``y_steps`` (m, n) at the strictly increasing step times ``t_steps``
    (m,) [s].

    In the interval (t_steps[i], t_steps[i + 1]] the polynomial through the steps i - 2 to
    i + 1 (shifted inwards at the start; through all m steps when m < 4): exact at the steps
    (to a rounding), and summed as the change from step i, so that a component that stays
    constant over the steps stays exactly constant between them.  The weights are the same
    for every component, so a linear invariant of the states (the hot spots' energy balance)
    holds between the steps as well.
    """
    t_steps = np.asarray(t_steps, dtype=float)
    y_steps = np.asarray(y_steps, dtype=float)
    t = np.asarray(t, dtype=float)
    m = t_steps.size
    k = min(POINTS, m)
    interval = np.clip(np.searchsorted(t_steps, t, side="left") - 1, 0, m - 2)
    first = np.clip(interval + 2 - k, 0, m - k)
    nodes = first[:, None] + np.arange(k)
    tn = t_steps[nodes]  # (n_t, k)
    weights = np.ones((t.size, k))
    for a in range(k):
        for b in range(k):
            if b != a:
                weights[:, a] *= (t - tn[:, b]) / (tn[:, a] - tn[:, b])
    base = y_steps[interval]
    return base + np.einsum("ta,tan->tn", weights, y_steps[nodes] - base[:, None, :])
