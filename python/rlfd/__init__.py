"""rlfd: reactive learning from demonstration, from NumPy.

The C++ library rlfd (DTW with learned weights, GMM / TP-GMM by EM with BIC, GMR, the elementary safety
field, the k-adapted CLIK and the ABB YuMi) behind a NumPy interface: arrays hold one sample per row, as
scikit-learn takes them; bad input raises ValueError naming the argument; fits, DTW and simulations
release the GIL. See docs/python.md.
"""

import numpy as _np

from ._rlfd import (  # noqa: F401
    __version__,
    ArmKinematics,
    ControlCommand,
    DtwAlignment,
    DtwLearnedWeights,
    DtwReferenceChoice,
    DtwResult,
    GaussianMixture,
    Gmr,
    GmmFit,
    GmmSelection,
    LinkEsf,
    PointEsf,
    ReactiveController,
    Simulation,
    TaskFrame,
    TaskParameterizedGmm,
    TpGmr,
    TpgmmFit,
    TpgmmSelection,
    YumiArm,
    align,
    align_pose,
    bic,
    dtw,
    dtw_pose,
    fit_gmm,
    fit_tpgmm,
    frame_data,
    learn_dtw_weights,
    link_esf,
    load_model,
    mixture_num_parameters,
    point_esf,
    save_model,
    select_gmm_components,
    select_reference,
    select_reference_pose,
    select_tpgmm_components,
    warp_to_reference,
)
from . import _rlfd

MODES = ("task", "null_space", "variant", "stop")
"""Names of Simulation.mode values 0..3 (the rows of the k table)."""


def cycle_count(duration, dt):
    """The number of control cycles in duration at cycle time dt: duration / dt rounded to the nearest whole
    number when within 1e-9 (relative) of one, else rounded down (as `rlfd simulate`)."""
    duration = float(duration)
    dt = float(dt)
    if not (_np.isfinite(duration) and duration > 0):
        raise ValueError("cycle_count: duration must be a finite number > 0, got %r" % duration)
    if not (_np.isfinite(dt) and dt > 0):
        raise ValueError("cycle_count: dt must be a finite number > 0, got %r" % dt)
    ratio = duration / dt
    nearest = round(ratio)
    return int(nearest if abs(ratio - nearest) <= 1e-9 * max(1.0, ratio) else _np.floor(ratio))


def obstacles_from_waypoints(waypoints, times):
    """Obstacle states at the given times from waypoints, in the format `rlfd simulate --obstacles` reads.

    waypoints: an (m, 6) array of rows [t, id, x, y, z, radius] (ids whole numbers >= 0; the rows of one id
    with increasing t; ids may interleave). Between two rows of an id the centre and the radius are linear in
    t and the velocity is that segment's; before its first row an obstacle holds the first row's place, from
    its last row on the last row's, with zero velocity. Returns an array (len(times), n_ids, 7) of
    [x, y, z, radius, vx, vy, vz], obstacles in increasing id.
    """
    w = _np.asarray(waypoints, dtype=float)
    if w.ndim != 2 or w.shape[1] != 6:
        raise ValueError("obstacles_from_waypoints: waypoints must have shape (m, 6) [t, id, x, y, z, radius], got %s"
                         % (w.shape,))
    if not _np.all(_np.isfinite(w)):
        raise ValueError("obstacles_from_waypoints: waypoints has a NaN or an infinity")
    ts = _np.asarray(times, dtype=float).reshape(-1)
    if not _np.all(_np.isfinite(ts)):
        raise ValueError("obstacles_from_waypoints: times has a NaN or an infinity")
    ids = w[:, 1]
    if _np.any(ids != _np.floor(ids)) or _np.any(ids < 0):
        raise ValueError("obstacles_from_waypoints: ids (column 1) must be whole numbers >= 0")
    if _np.any(w[:, 5] < 0):
        raise ValueError("obstacles_from_waypoints: radii (column 5) must be >= 0")
    unique = _np.unique(ids)
    out = _np.zeros((ts.size, unique.size, 7))
    for o, ident in enumerate(unique):
        rows = w[ids == ident]
        if _np.any(_np.diff(rows[:, 0]) <= 0):
            raise ValueError("obstacles_from_waypoints: the times of obstacle %d are not increasing" % int(ident))
        tk = rows[:, 0]
        for n, t in enumerate(ts):
            if t < tk[0] or t >= tk[-1]:
                k = 0 if t < tk[0] else len(tk) - 1
                out[n, o, 0:3] = rows[k, 2:5]
                out[n, o, 3] = rows[k, 5]
                continue
            k = int(_np.searchsorted(tk, t, side="right")) - 1
            span = tk[k + 1] - tk[k]
            f = (t - tk[k]) / span
            out[n, o, 0:3] = rows[k, 2:5] + f * (rows[k + 1, 2:5] - rows[k, 2:5])
            out[n, o, 3] = rows[k, 5] + f * (rows[k + 1, 5] - rows[k, 5])
            out[n, o, 4:7] = (rows[k + 1, 2:5] - rows[k, 2:5]) / span
    return out


def simulate(model, frames, q0, *, dt, duration=None, cycles=None, obstacles=None, arm="left",
             attached_capsules=None, **settings):
    """A closed-loop kinematic run of the YuMi arm with the ReactiveController, as `rlfd simulate`.

    model: an 8-D TaskParameterizedGmm [t, x, y, z, qw, qx, qy, qz] with time as input; frames: its P task
    frames (TaskFrame); q0: the start (7,), inside the joint limits. The run has `cycles` cycles, or
    cycle_count(duration, dt): at t = n dt the obstacles are placed at t, step(t, q, obstacles, dt) gives
    qdot and q <- q + qdot dt. obstacles: None; an (m, 6) array of waypoints [t, id, x, y, z, radius] (see
    obstacles_from_waypoints); or the states per cycle, (cycles, n, 7) [x, y, z, radius, vx, vy, vz].
    attached_capsules: (p0, p1, radius) in tool coordinates, attached before the run. Other keywords are
    ReactiveController settings (policy='paper' | 'clik-only' | 'no-avoidance', ...). The GIL is released
    while it runs. Returns a Simulation.
    """
    if (duration is None) == (cycles is None):
        raise ValueError("simulate: give exactly one of duration and cycles")
    n = cycle_count(duration, dt) if cycles is None else int(cycles)
    if n < 1:
        raise ValueError("simulate: duration %r is shorter than one dt (%r)" % (duration, dt))
    states = None
    if obstacles is not None:
        a = _np.asarray(obstacles, dtype=float)
        if a.ndim == 2 and a.shape[1] == 6:
            states = obstacles_from_waypoints(a, _np.arange(n) * float(dt))
        elif a.ndim == 3 and a.shape[0] == n and a.shape[2] == 7:
            states = _np.ascontiguousarray(a)
        else:
            raise ValueError("simulate: obstacles must be (m, 6) waypoints [t, id, x, y, z, radius] or (%d, n, 7) "
                             "states per cycle, got shape %s" % (n, a.shape))
    return _rlfd._simulate(model, frames, q0, dt, n, states, arm, attached_capsules, **settings)


__all__ = [name for name in dir() if not name.startswith("_")]
