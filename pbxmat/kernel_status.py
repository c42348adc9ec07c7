"""Status codes of the compiled kernels: one namespace for every kernel that reports a failure.

A kernel returns its code (the mixed-control solve) or stores it with where and when it happened
(the material update, the column); Python turns it into a ``SolverError`` naming the time, the
point and the variable (``pbxmat.material.update.raise_update_failure``,
``pbxmat.point.control.raise_control_failure``, the column's ``_raise_failure``).  0 is success.
"""

#: no failure
OK = 0
#: a state, stress or residual turned non-finite
NON_FINITE = 1
#: an iteration (the mixed-control solve) did not meet its tolerance
NOT_CONVERGED = 2
#: a linear system (a mixed-control matrix) is singular (``pbxmat.linalg``)
SINGULAR = 3
#: a material update would need more than its subcycle limit (a runaway material rate)
TOO_STIFF = 4
#: the column's implicit wall-friction update did not converge
FRICTION_FAILED = 5
#: the column's sample buffer is full (its time step grew beyond the buffer's margin)
SAMPLES_FULL = 6
#: the r-z model's node velocities turned non-finite
NODES_NON_FINITE = 7
