#!/usr/bin/env python3
"""The paper's figures (Figs. 5-7 and 9), the success-against-speed chart and an animation of the arm
avoiding an obstacle, from the files of one rlfd_pick_and_pour run.

    /usr/bin/python3 examples/pick_and_pour/plot_figures.py RUN_DIR [--out DIR]

RUN_DIR is the --out folder of rlfd_pick_and_pour. The script reads only what the program writes:
demos/, aligned_equal/, aligned_learned/, weights.csv, pick_and_pour.model, gmr/, trials.csv and
cycles.csv (docs/pick-and-pour.md, docs/file-formats.md). It writes into DIR (default RUN_DIR/figures)
and prints the path of every file it wrote, one per line:

    fig5_alignment.png       demonstrations before and after DTW, equal and learned weights; α(t), β(t)
    fig6_components.png      TP-GMM components in each task frame; the generalised attractor
    fig7_tube.png            GMR x, y, z and orientation over time, the ±λσ tube, an executed trial
    fig9_avoidance.png       end effector and obstacle in x-y with the tube; ESF_min and k over time
    success_vs_speed.png     success and clearance against obstacle speed, the three controllers
    avoidance.gif            the arm's capsules, the obstacles, the can and the bucket in 3-D

The GMR of a trial's frames (the tube of Figs. 7 and 9) is computed here from the model file: the
product of the frames' Gaussians (Eq. 4), then GMR on time, as the controller does; the result is
checked against the controller's own target (xn, yn, zn in cycles.csv). The arm is drawn by forward
kinematics of the YuMi left arm (include/rlfd/robot/yumi.hpp: URDF DH table, base transform, link
capsules, Smart Gripper TCP), checked against the TCP positions x, y, z in cycles.csv.

A missing or malformed input file is refused with one line naming it (exit status 1).
Needs NumPy, Matplotlib and Pillow (Debian: python3-numpy python3-matplotlib python3-pil).
"""

import argparse
import io
import math
import os
import sys

try:
    import numpy as np
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import animation
    from matplotlib.patches import Circle, Ellipse, Patch, Polygon, Rectangle
    from matplotlib.collections import PatchCollection
    from PIL import Image
except ImportError as error:  # pragma: no cover - depends on the machine
    sys.stderr.write("plot_figures: needs NumPy, Matplotlib and Pillow (Debian: python3-numpy python3-matplotlib "
                     "python3-pil; scripts/deps installs them): %s\n" % error)
    sys.exit(3)

PROG = "plot_figures"

# ---------------------------------------------------------------------------------------------- constants

# The scene of examples/pick_and_pour/task.hpp (struct Scene) [m]; the program does not write it.
CAN_RADIUS = 0.033
CAN_HEIGHT = 0.12
GRASP_HEIGHT = 0.07  # the TCP on the can's axis this far above its bottom
BUCKET_RADIUS = 0.09
BUCKET_HEIGHT = 0.10

# The YuMi left arm (include/rlfd/robot/yumi.hpp, URDF geometry, Smart Gripper TCP), physical joint order.
# Standard DH rows (a, alpha, d, theta_offset): A_i = Rz(q_i + offset) Tz(d) Tx(a) Rx(alpha).
_HALF_PI = 1.5707963267948966
YUMI_DH = np.array([
    [-0.03, -_HALF_PI, 0.1, 0.0],
    [0.03, _HALF_PI, 0.0, 0.0],
    [0.04188, -_HALF_PI, 0.25156, 0.0],
    [-0.0405, _HALF_PI, 0.0, _HALF_PI],
    [0.027, -_HALF_PI, 0.265, 0.0],
    [-0.027, _HALF_PI, 0.0, 0.0],
    [0.0, 0.0, 0.036, 0.0],
])
# yumi_body -> DH frame 0 (rotation row-major, translation).
YUMI_BASE_R = np.array([
    [0.5715600334470412, 0.10484681413680653, 0.81383430360938858],
    [-0.61697771433947779, 0.70878713901555546, 0.34199311626782281],
    [-0.54097839899061606, -0.697587225464676, 0.46980254862446713],
])
YUMI_BASE_P = np.array([0.05355, 0.0725, 0.41492])
YUMI_TCP_OFFSET = 0.1142  # tool0 -> TCP along tool0's z


def _capsule_from_cylinder(frame, axis, point, s_min, s_max, radius):
    u = np.zeros(3)
    u["xyz".index(axis[1])] = 1.0 if axis[0] == "+" else -1.0
    point = np.asarray(point, float)
    return frame, point + s_min * u, point + s_max * u, radius


# Link capsules on DH frames 1..7 and the gripper on frame 7 (yumi_capsules()).
YUMI_CAPSULES = [
    _capsule_from_cylinder(1, "-y", [0.0161, 0.0, 0.0158], -0.1000, 0.0489, 0.0825),
    _capsule_from_cylinder(2, "+z", [-0.0154, -0.0190, 0.0], -0.0483, 0.1728, 0.0793),
    _capsule_from_cylinder(3, "-y", [-0.0228, 0.0, 0.0210], -0.0787, 0.0482, 0.0759),
    _capsule_from_cylinder(4, "+z", [0.0195, -0.0201, 0.0], -0.0482, 0.1646, 0.0747),
    _capsule_from_cylinder(5, "-y", [-0.0139, 0.0, 0.0172], -0.1004, 0.0320, 0.0631),
    _capsule_from_cylinder(6, "+z", [0.0124, -0.0170, 0.0], -0.0663, 0.0328, 0.0584),
    _capsule_from_cylinder(7, "+z", [0.0, 0.0, 0.0], -0.0180, 0.0055, 0.0315),
    _capsule_from_cylinder(7, "+z", [0.0, 0.0039, 0.0], 0.0, 0.0971, 0.0420),
]

# The rows of the k table (control/k_adaptation.hpp, ControlMode) as cycles.csv's `mode` numbers them.
MODE_NAMES = ["task (ESF_min > ρ0)", "null space (ρ1 < ESF_min ≤ ρ0)", "variant (ESF_min ≤ ρ1)", "stop (ESF_min ≤ 0)"]
MODE_SHORT = ["task", "null space", "variant", "stop"]
MODE_COLOURS = ["#e8f4e8", "#fff3c4", "#ffd8b0", "#f7b6b6"]
CONTROLLERS = ["paper", "clik-only", "no-avoidance"]
CONTROLLER_COLOURS = {"paper": "#1f77b4", "clik-only": "#ff7f0e", "no-avoidance": "#7f7f7f"}
# Obstacle-speed bins of the program's table.md (crossing and crowd trials).
SPEED_BINS = [(0.0, 0.25, "0.05–0.25"), (0.25, 0.5, "0.25–0.50"), (0.5, 0.75, "0.50–0.75"), (0.75, 1.0 + 1e-9, "0.75–1.00")]


# The figures, by their --only names.
FIGURE_NAMES = ["fig5", "fig6", "fig7", "fig9", "speed", "gif"]


class InputError(Exception):
    """A missing or malformed input file; the message names it."""


# ------------------------------------------------------------------------------------------------ reading


def _open(path):
    if not os.path.isfile(path):
        raise InputError("%s: file not found (written by rlfd_pick_and_pour)" % path)
    try:
        return open(path, "r", encoding="utf-8", newline="")
    except OSError as e:
        raise InputError("%s: cannot read: %s" % (path, e.strerror))


def _number(text, path, line, name):
    text = text.strip()
    if text == "":
        return math.nan
    try:
        return float(text)
    except ValueError:
        raise InputError("%s:%d: column '%s': '%s' is not a number" % (path, line, name, text))


class Table:
    """A CSV table: numeric columns as float arrays (an empty field is NaN), text columns as lists."""

    def __init__(self, path, columns, data, lines):
        self.path, self.columns, self._data, self.lines = path, columns, data, lines

    def __getitem__(self, name):
        return self._data[name]

    def __contains__(self, name):
        return name in self._data

    def __len__(self):
        return len(self.lines)

    def rows(self, mask):
        return Table(self.path, self.columns, {k: (v[mask] if isinstance(v, np.ndarray) else [x for x, m in zip(v, mask) if m])
                                               for k, v in self._data.items()}, [l for l, m in zip(self.lines, mask) if m])


def read_csv(path, required, text=(), prefixes=None, allow_empty=False):
    """Reads a CSV file in the library's layout (io/csv.hpp: '#' comments, a header line, comma-separated
    fields). `required`: columns that must be present; `text`: columns kept as strings; `prefixes`: when
    given, only data lines starting with one of these strings are read (for the large cycles.csv)."""
    with _open(path) as f:
        header = None
        names = []
        cols = {}
        lines = []
        for lineno, raw in enumerate(f, 1):
            if header is not None and prefixes is not None and not raw.startswith(prefixes):
                continue
            s = raw.rstrip("\r\n")
            if not s.strip() or s.lstrip().startswith("#"):
                continue
            fields = s.split(",")
            if header is None:
                header = [x.strip() for x in fields]
                if len(set(header)) != len(header) or "" in header:
                    raise InputError("%s:%d: the header has empty or repeated column names" % (path, lineno))
                missing = [c for c in required if c not in header]
                if missing:
                    raise InputError("%s:%d: no column '%s' in the header" % (path, lineno, missing[0]))
                names = header
                cols = {c: [] for c in names}
                continue
            if len(fields) != len(names):
                raise InputError("%s:%d: %d fields, the header has %d" % (path, lineno, len(fields), len(names)))
            for c, v in zip(names, fields):
                cols[c].append(v.strip() if c in text else _number(v, path, lineno, c))
            lines.append(lineno)
        if header is None:
            raise InputError("%s: no header line" % path)
        if not lines and not allow_empty:
            raise InputError("%s: no data rows" % path)
    data = {c: (v if c in text else np.asarray(v, float)) for c, v in cols.items()}
    for c in required:  # a required number may be infinite (e.g. ESF_min without obstacles), not absent or NaN
        if c not in text and np.any(np.isnan(data[c])):
            bad = lines[int(np.argmax(np.isnan(data[c])))]
            raise InputError("%s:%d: column '%s' is empty or NaN" % (path, bad, c))
    return Table(path, names, data, lines)


POSE_COLUMNS = ["t", "x", "y", "z", "qw", "qx", "qy", "qz"]


def read_pose(path):
    t = read_csv(path, POSE_COLUMNS)
    m = np.column_stack([t[c] for c in POSE_COLUMNS])
    if not np.all(np.isfinite(m)):
        raise InputError("%s: a sample is not finite" % path)
    if len(m) > 1 and np.any(np.diff(m[:, 0]) <= 0):
        raise InputError("%s: time is not increasing" % path)
    return m


def demo_files(run, folder):
    d = os.path.join(run, folder)
    if not os.path.isdir(d):
        raise InputError("%s: folder not found (written by rlfd_pick_and_pour)" % d)
    names = [n for n in os.listdir(d) if n.startswith("demo_") and n.endswith(".csv") and n[5:-4].isdigit()]
    names.sort(key=lambda n: int(n[5:-4]))  # by demonstration number
    if not names:
        raise InputError("%s: no demo_NN.csv files" % d)
    return [os.path.join(d, n) for n in names]


def read_frames(path):
    """demo,frame,x,y,z,qw,qx,qy,qz -> {demo: [(p, q), ...] in frame order}."""
    t = read_csv(path, ["demo", "frame", "x", "y", "z", "qw", "qx", "qy", "qz"])
    out = {}
    for i in range(len(t)):
        d, f = int(t["demo"][i]), int(t["frame"][i])
        p = np.array([t["x"][i], t["y"][i], t["z"][i]])
        q = np.array([t["qw"][i], t["qx"][i], t["qy"][i], t["qz"][i]])
        n = np.linalg.norm(q)
        if not (np.all(np.isfinite(p)) and np.isfinite(n) and n > 0.5):
            raise InputError("%s:%d: not a pose (position and unit quaternion)" % (path, t.lines[i]))
        out.setdefault(d, {})[f] = (p, q / n)
    frames = {}
    for d, fs in out.items():
        if sorted(fs) != list(range(1, len(fs) + 1)):
            raise InputError("%s: demonstration %d's frames are not numbered 1..P" % (path, d))
        frames[d] = [fs[k] for k in sorted(fs)]
    return frames


class Model:
    """A TP-GMM in the library's model file (io/model_io.hpp, format version 1)."""

    def __init__(self, priors, means, covs, columns):
        self.priors, self.means, self.covs, self.columns = priors, means, covs, columns  # (K,), (K,P,D), (K,P,D,D)

    @property
    def num_components(self):
        return len(self.priors)


def read_model(path):
    with _open(path) as f:
        tokens = []
        for lineno, raw in enumerate(f, 1):
            for tok in raw.split("#", 1)[0].split():
                tokens.append((tok, lineno))
    pos = [0]

    def fail(msg):
        line = tokens[min(pos[0], len(tokens) - 1)][1] if tokens else 1
        raise InputError("%s:%d: %s" % (path, line, msg))

    def word(expected=None):
        if pos[0] >= len(tokens):
            fail("the file ends early" + (" (expected '%s')" % expected if expected else ""))
        tok = tokens[pos[0]][0]
        if expected is not None and tok != expected:
            fail("expected '%s', found '%s'" % (expected, tok))
        pos[0] += 1
        return tok

    def number():
        tok = word()
        try:
            v = float(tok)
        except ValueError:
            pos[0] -= 1
            fail("expected a number, found '%s'" % tok)
        if not math.isfinite(v):
            pos[0] -= 1
            fail("a number is not finite")
        return v

    def integer():
        v = number()
        if v != int(v) or v < 1:
            pos[0] -= 1
            fail("expected a whole number >= 1")
        return int(v)

    word("rlfd-model")
    version = word()
    if version != "1":
        pos[0] -= 1
        fail("model format version %s, this script reads version 1" % version)
    word("type")
    if word() != "tpgmm":
        pos[0] -= 1
        fail("expected a tpgmm model")
    word("dim")
    D = integer()
    word("frames")
    P = integer()
    word("components")
    K = integer()
    columns = None
    layout = None
    while pos[0] < len(tokens) and tokens[pos[0]][0] != "component":
        key = word()
        if key == "columns":
            columns = [word() for _ in range(D)]
        elif key == "input_dims":
            dims = [int(number())]
            if dims != [0]:
                fail("the input dimension is not time (dimension 0)")
        elif key == "input_range":
            number(), number()
        elif key == "frame_layout":
            layout = word()
        elif key == "regularization":
            number()
        else:
            pos[0] -= 1
            fail("unknown keyword '%s'" % key)
    if D != 8 or layout != "pose":
        fail("expected the 8-D pose layout [t, x, y, z, qw, qx, qy, qz] with frame_layout pose")
    priors = np.zeros(K)
    means = np.zeros((K, P, D))
    covs = np.zeros((K, P, D, D))
    for k in range(K):
        word("component")
        if integer() != k + 1:
            pos[0] -= 1
            fail("components are not numbered 1..%d" % K)
        word("prior")
        priors[k] = number()
        for p in range(P):
            word("frame")
            if integer() != p + 1:
                pos[0] -= 1
                fail("frames are not numbered 1..%d" % P)
            word("mean")
            means[k, p] = [number() for _ in range(D)]
            word("covariance")
            covs[k, p] = np.array([number() for _ in range(D * D)]).reshape(D, D)
            c = covs[k, p]
            if not np.allclose(c, c.T, rtol=1e-9, atol=0) or np.any(np.linalg.eigvalsh(0.5 * (c + c.T)) <= 0):
                fail("component %d, frame %d: the covariance is not symmetric positive definite" % (k + 1, p + 1))
    word("end")
    if abs(priors.sum() - 1) > 1e-6 or np.any(priors < 0):
        raise InputError("%s: the priors are not >= 0 with sum 1" % path)
    return Model(priors, means, covs, columns)


# ----------------------------------------------------------------------------------------------- geometry


def quat_to_rot(q):
    """Rotation matrices of (w, x, y, z) quaternions, shape (..., 4) -> (..., 3, 3)."""
    q = np.asarray(q, float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def quat_left(q):
    """The matrix L(q) with L(q) p = q ⊗ p (Hamilton), the quaternion block of a pose frame's A."""
    w, x, y, z = q
    return np.array([[w, -x, -y, -z], [x, w, -z, y], [y, z, w, -x], [z, -y, x, w]])


def frame_matrix(p, q):
    """A = blockdiag(1, R(q), L(q)), b = [0, p, 0] for the 8-D layout [t, x, y, z, qw, qx, qy, qz]."""
    A = np.zeros((8, 8))
    A[0, 0] = 1
    A[1:4, 1:4] = quat_to_rot(q)
    A[4:8, 4:8] = quat_left(q)
    b = np.zeros(8)
    b[1:4] = p
    return A, b


def can_tilt_deg(quats):
    """Tilt of the grasped can's axis (the tool's y axis) from the vertical [deg]."""
    R = quat_to_rot(quats)
    return np.degrees(np.arccos(np.clip(R[..., 2, 1], -1, 1)))


def yumi_frames(q):
    """Forward kinematics of the YuMi left arm: q (N, 7) -> transforms of DH frames 0..7 and the TCP,
    shape (N, 9, 4, 4), in the base frame yumi_body."""
    q = np.atleast_2d(q)
    n = len(q)
    T = np.zeros((n, 9, 4, 4))
    base = np.eye(4)
    base[:3, :3], base[:3, 3] = YUMI_BASE_R, YUMI_BASE_P
    T[:, 0] = base
    for i, (a, alpha, d, offset) in enumerate(YUMI_DH):
        th = q[:, i] + offset
        c, s = np.cos(th), np.sin(th)
        ca, sa = math.cos(alpha), math.sin(alpha)
        A = np.zeros((n, 4, 4))
        A[:, 0, 0], A[:, 0, 1], A[:, 0, 2], A[:, 0, 3] = c, -s * ca, s * sa, a * c
        A[:, 1, 0], A[:, 1, 1], A[:, 1, 2], A[:, 1, 3] = s, c * ca, -c * sa, a * s
        A[:, 2, 1], A[:, 2, 2], A[:, 2, 3] = sa, ca, d
        A[:, 3, 3] = 1
        T[:, i + 1] = T[:, i] @ A
    tcp = np.eye(4)
    tcp[2, 3] = YUMI_TCP_OFFSET
    T[:, 8] = T[:, 7] @ tcp
    return T


def yumi_capsules(T):
    """Capsule segments of one configuration's frames T (9, 4, 4): list of (a, b, radius)."""
    out = []
    for frame, p0, p1, r in YUMI_CAPSULES:
        R, o = T[frame, :3, :3], T[frame, :3, 3]
        out.append((o + R @ p0, o + R @ p1, r))
    return out


def cylinder_point_distance(bottom, axis, height, radius, p):
    """Signed distance from p to a solid cylinder (criteria.hpp's cylinder_point_distance): > 0 outside."""
    d = p - bottom
    along = float(d @ axis)
    radial = float(np.linalg.norm(d - along * axis))
    dz = max(-along, along - height)
    dr = radial - radius
    if dz <= 0 and dr <= 0:
        return max(dz, dr)
    return math.hypot(max(dz, 0.0), max(dr, 0.0))


def outline_xy(ends, radius, disc_axis=None, n=24):
    """The outline, seen from above (x-y), of the balls of `radius` at both ends of a segment (a capsule:
    its projection exactly), or with `disc_axis` of the discs normal to it there (a cylinder's end faces):
    the convex hull of the projected points, counter-clockwise."""
    th = np.linspace(0, 2 * math.pi, n, endpoint=False)
    pts = []
    for c in ends:
        if disc_axis is None:
            pts += [c[:2] + radius * np.array([math.cos(a), math.sin(a)]) for a in th]
        else:
            u = np.asarray(disc_axis, float)
            e1 = np.cross(u, [1.0, 0, 0] if abs(u[0]) < 0.9 else [0, 1.0, 0])
            e1 /= np.linalg.norm(e1)
            e2 = np.cross(u, e1)
            pts += [(c + radius * (math.cos(a) * e1 + math.sin(a) * e2))[:2] for a in th]
    pts = sorted(map(tuple, pts))

    def half(points):
        h = []
        for p in points:
            while len(h) >= 2 and ((h[-1][0] - h[-2][0]) * (p[1] - h[-2][1]) - (h[-1][1] - h[-2][1]) * (p[0] - h[-2][0])) <= 0:
                h.pop()
            h.append(p)
        return h

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def segment_point_distance(a, b, c):
    ab = b - a
    L2 = float(ab @ ab)
    s = 0.0 if L2 == 0 else min(1.0, max(0.0, float((c - a) @ ab) / L2))
    return float(np.linalg.norm(a + s * ab - c))


def placement_rule(frames, path):
    """How the program orients an object's frame (can, bucket) for a placement, read off the
    demonstrations' frames: each object frame with one fixed orientation, or every object frame's x axis
    pointing away from one common point (both are conventions task.hpp has used). Returns
    f(frame_index, xy) -> unit quaternion."""
    objects = [(p, q) for fs in frames.values() for p, q in fs[1:]]
    if not objects:
        raise InputError("%s: no object frames (expected base, can, bucket)" % path)
    P = len(next(iter(frames.values())))
    fixed = {}
    for k in range(1, P):
        qs = [fs[k][1] for fs in frames.values()]
        if all(abs(abs(float(q @ qs[0])) - 1) < 1e-9 for q in qs):
            fixed[k] = qs[0]
    if len(fixed) == P - 1:
        return lambda k, xy: fixed[k]
    rows, rhs = [], []
    for p, q in objects:
        d = quat_to_rot(q)[:2, 0]
        n = np.array([-d[1], d[0]])
        rows.append(n)
        rhs.append(n @ p[:2])
    S, *_ = np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)

    def facing(xy):
        yaw = math.atan2(xy[1] - S[1], xy[0] - S[0])
        return np.array([math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)])

    worst = max(1 - abs(float(facing(p[:2]) @ q)) for p, q in objects)
    if worst > 1e-9:
        raise InputError("%s: the object frames neither share one orientation nor face one common point; "
                         "cannot place the frames of a trial" % path)
    return lambda k, xy: facing(xy)


# ------------------------------------------------------------------------------------------ TP-GMM and GMR


def product_of_frames(model, frames):
    """Eq. (4): the mixture in the world for frames [(A, b)] (product of every frame's Gaussian)."""
    K, P, D = model.means.shape
    mu = np.zeros((K, D))
    sigma = np.zeros((K, D, D))
    for k in range(K):
        lam = np.zeros((D, D))
        eta = np.zeros(D)
        for p, (A, b) in enumerate(frames):
            m = A @ model.means[k, p] + b
            S = A @ model.covs[k, p] @ A.T
            Si = np.linalg.inv(S)
            lam += Si
            eta += Si @ m
        sigma[k] = np.linalg.inv(lam)
        sigma[k] = 0.5 * (sigma[k] + sigma[k].T)
        mu[k] = sigma[k] @ eta
    return mu, sigma


def gmr(priors, mu, sigma, times):
    """GMR from time (dimension 0) to the other 7: mean (T, 7) with the quaternion block re-normalised,
    covariance (T, 7, 7) with the spread of the component means."""
    times = np.asarray(times, float)
    st = sigma[:, 0, 0]
    log_h = np.log(priors)[None, :] - 0.5 * np.log(2 * math.pi * st)[None, :] - 0.5 * (times[:, None] - mu[None, :, 0]) ** 2 / st[None, :]
    log_h -= log_h.max(axis=1, keepdims=True)
    h = np.exp(log_h)
    h /= h.sum(axis=1, keepdims=True)
    gain = sigma[:, 1:, 0] / st[:, None]  # (K, 7)
    mu_i = mu[None, :, 1:] + gain[None] * (times[:, None, None] - mu[None, :, 0:1])  # (T, K, 7)
    cond = sigma[:, 1:, 1:] - np.einsum("ki,kj->kij", sigma[:, 1:, 0], sigma[:, 0, 1:]) / st[:, None, None]
    mean = np.einsum("tk,tki->ti", h, mu_i)
    dev = mu_i - mean[:, None, :]
    cov = np.einsum("tk,kij->tij", h, cond) + np.einsum("tk,tki,tkj->tij", h, dev, dev)
    q = mean[:, 3:7]
    mean[:, 3:7] = q / np.linalg.norm(q, axis=1, keepdims=True)
    return mean, cov


def orientation_sigma(mean_q, cov):
    """σ_θ = 2 √tr(P Σ_q P), P = I − q_n q_nᵀ: the tube's orientation width (docs/theory.md §6)."""
    out = np.zeros(len(mean_q))
    for i, (q, C) in enumerate(zip(mean_q, cov[:, 3:7, 3:7])):
        P = np.eye(4) - np.outer(q, q)
        out[i] = 2 * math.sqrt(max(np.trace(P @ C @ P), 0.0))
    return out


def quat_angle(a, b):
    """Sign-invariant rotation angle between unit quaternions, row by row [rad]."""
    d = np.abs(np.sum(a * b, axis=1)) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
    return 2 * np.arccos(np.clip(d, 0, 1))


# ------------------------------------------------------------------------------------------------ the run


class Run:
    """Lazy access to one run's files."""

    def __init__(self, folder):
        if not os.path.isdir(folder):
            raise InputError("%s: run folder not found (the --out folder of rlfd_pick_and_pour)" % folder)
        self.folder = folder
        self._cache = {}

    def path(self, *parts):
        return os.path.join(self.folder, *parts)

    def _get(self, key, fn):
        if key not in self._cache:
            self._cache[key] = fn()
        return self._cache[key]

    @property
    def model(self):
        return self._get("model", lambda: read_model(self.path("pick_and_pour.model")))

    @property
    def demo_frames(self):
        return self._get("frames", lambda: read_frames(self.path("demos", "frames.csv")))

    @property
    def placement_rule(self):
        return self._get("rule", lambda: placement_rule(self.demo_frames, self.path("demos", "frames.csv")))

    @property
    def table_z(self):
        return float(next(iter(self.demo_frames.values()))[1][0][2])

    @property
    def trials(self):
        cols = ["scenario", "controller", "trial", "can_x", "can_y", "bucket_x", "bucket_y", "max_speed", "success",
                "clearance_ok", "min_clearance", "min_esf"]
        return self._get("trials", lambda: read_csv(self.path("trials.csv"), cols, text=("scenario", "controller")))

    def frames_for(self, can_xy, bucket_xy):
        """The task frames (base, can, bucket) of a placement, as (A, b) pairs."""
        z = self.table_z
        rule = self.placement_rule
        poses = [(np.zeros(3), np.array([1.0, 0, 0, 0]))]
        for k, xy in ((1, can_xy), (2, bucket_xy)):
            poses.append((np.array([xy[0], xy[1], z]), rule(k, xy)))
        return [frame_matrix(*pose) for pose in poses]

    def cycles(self, wanted):
        """Rows of cycles.csv for the (scenario, controller, trial) keys in `wanted` -> {key: Table}; one pass
        over the file reads every key not read before."""
        cache = self._cache.setdefault("cycles", {})
        missing = sorted({k for k in wanted if k not in cache})
        path = self.path("cycles.csv")
        required = ["scenario", "controller", "trial", "t"] + ["q%d" % i for i in range(1, 8)] + \
                   ["x", "y", "z", "qw", "qx", "qy", "qz", "xn", "yn", "zn", "can_x", "can_y", "can_z",
                    "bucket_x", "bucket_y", "bucket_z", "mode", "k", "esf_min", "clearance"]
        if missing:
            prefixes = tuple("%s,%s,%d," % k for k in missing)
            table = read_csv(path, required, text=("scenario", "controller", "trial"), prefixes=prefixes, allow_empty=True)
            keys = [(a, b, d) for a, b, d in zip(table["scenario"], table["controller"], table["trial"])]
            for s, c, t in missing:
                mask = np.array([k == (s, c, str(t)) for k in keys], bool)
                if not mask.any():
                    raise InputError("%s: no cycles of trial %s/%s/%d (was the run made with --cycles none?)" % (path, s, c, t))
                rows = table.rows(mask)
                if np.any(np.diff(rows["t"]) <= 0):
                    raise InputError("%s: trial %s/%s/%d: time is not increasing" % (path, s, c, t))
                for name in required[3:]:
                    if name not in ("esf_min", "clearance") and not np.all(np.isfinite(rows[name])):
                        bad = rows.lines[int(np.argmin(np.isfinite(rows[name])))]
                        raise InputError("%s:%d: column '%s' is not finite" % (path, bad, name))
                cache[(s, c, t)] = rows
        return {k: cache[k] for k in wanted}


def obstacles_of(rows):
    """Obstacle spheres of cycles rows: centres (N, M, 3) and radii (N, M), NaN where absent."""
    idx = []
    i = 1
    while ("o%d_x" % i) in rows:
        idx.append(i)
        i += 1
    n = len(rows["t"])
    c = np.full((n, len(idx), 3), np.nan)
    r = np.full((n, len(idx)), np.nan)
    for j, i in enumerate(idx):
        c[:, j] = np.column_stack([rows["o%d_%s" % (i, a)] for a in "xyz"])
        r[:, j] = rows["o%d_r" % i]
    keep = [j for j in range(len(idx)) if np.any(np.isfinite(r[:, j]))]
    return c[:, keep], r[:, keep]


def tcp_of(rows):
    return np.column_stack([rows["x"], rows["y"], rows["z"]])


def check_fk(rows, path):
    """The YuMi model here against the TCP positions the program wrote."""
    q = np.column_stack([rows["q%d" % i] for i in range(1, 8)])
    step = max(1, len(q) // 200)
    T = yumi_frames(q[::step])
    err = np.max(np.abs(T[:, 8, :3, 3] - tcp_of(rows)[::step]))
    if err > 1e-4:
        raise InputError("%s: the TCP of q1..q7 misses x, y, z by %.3g m; the script draws the YuMi left arm "
                         "(URDF geometry, Smart Gripper TCP) of include/rlfd/robot/yumi.hpp" % (path, err))


def trial_tube(run, rows, trial_row):
    """GMR of the model for a trial's frames at the model times its controller used (column t_model: the
    task clock's; t where a run has no such column), the bucket frame following the bucket: mean (N, 7),
    covariance (N, 7, 7). Checked against the controller's target xn, yn, zn."""
    trials = run.trials
    can_xy = (trials["can_x"][trial_row], trials["can_y"][trial_row])
    t = rows["t_model"] if "t_model" in rows else rows["t"]
    if not np.all(np.isfinite(t)):
        raise InputError("%s:%d: column 't_model' is not finite" % (run.path("cycles.csv"), rows.lines[int(np.argmin(np.isfinite(t)))]))
    bxy = np.column_stack([rows["bucket_x"], rows["bucket_y"]])
    mean = np.zeros((len(t), 7))
    cov = np.zeros((len(t), 7, 7))
    keys, inverse = np.unique(np.round(bxy, 9), axis=0, return_inverse=True)
    inverse = np.ravel(inverse)
    model = run.model
    for j, b in enumerate(keys):
        sel = inverse == j
        mu, sigma = product_of_frames(model, run.frames_for(can_xy, b))
        mean[sel], cov[sel] = gmr(model.priors, mu, sigma, t[sel])
    target = np.column_stack([rows["xn"], rows["yn"], rows["zn"]])
    err = np.max(np.abs(mean[:, :3] - target))
    if err > 5e-4:
        raise InputError("%s: the GMR of pick_and_pour.model for this trial's frames misses the controller's target "
                         "xn, yn, zn by %.3g m" % (run.path("cycles.csv"), err))
    return mean, cov


# ------------------------------------------------------------------------------------------------ choices


def pick_trial(run, scenarios, prefer_threat):
    """A trial of the paper's controller: the first scenario in `scenarios` that the run has; among its
    trials a successful one; with prefer_threat the one the no-avoidance baseline came closest to
    hitting (else the lowest index). Returns (scenario, trial index, row in trials.csv)."""
    tr = run.trials
    for scen in scenarios:
        rows = [i for i in range(len(tr)) if tr["scenario"][i] == scen and tr["controller"][i] == "paper"]
        if not rows:
            continue
        ok = [i for i in rows if tr["success"][i] == 1] or rows
        if prefer_threat:
            base = {int(tr["trial"][i]): tr["min_clearance"][i] for i in range(len(tr))
                    if tr["scenario"][i] == scen and tr["controller"][i] == "no-avoidance"}
            if base:
                ok.sort(key=lambda i: (base.get(int(tr["trial"][i]), math.inf), tr["trial"][i]))
            else:
                ok.sort(key=lambda i: (tr["min_esf"][i], tr["trial"][i]))
        else:
            ok.sort(key=lambda i: tr["trial"][i])
        i = ok[0]
        return scen, int(tr["trial"][i]), i
    raise InputError("%s: no trial of the paper's controller in scenario %s" % (tr.path, " or ".join(scenarios)))


def row_of(run, scenario, controller, trial):
    tr = run.trials
    for i in range(len(tr)):
        if tr["scenario"][i] == scenario and tr["controller"][i] == controller and int(tr["trial"][i]) == trial:
            return i
    return None


# ------------------------------------------------------------------------------------------------ figures


def save(fig, path, dpi, compact):
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    buf.seek(0)
    img = Image.open(buf)
    if compact:
        img = img.convert("RGB").quantize(colors=128, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    img.save(path, format="PNG", optimize=True)
    return path


def spread(demos):
    """Mean over sample index of the RMS distance of the demonstrations' values to their mean [units]."""
    n = min(len(d) for d in demos)
    a = np.stack([d[:n] for d in demos])
    return float(np.mean(np.sqrt(np.mean((a - a.mean(axis=0)) ** 2, axis=0))))


def reference_index(aligned, raw):
    """The reference: the demonstration DTW left unchanged (it is aligned onto itself)."""
    for i, (a, r) in enumerate(zip(aligned, raw)):
        if a.shape == r.shape and np.allclose(a[:, :4], r[:, :4], atol=1e-9):
            return i
    return None


def fig5(run, out, dpi, compact):
    raw = [read_pose(p) for p in demo_files(run.folder, "demos")]
    equal = [read_pose(p) for p in demo_files(run.folder, "aligned_equal")]
    learned = [read_pose(p) for p in demo_files(run.folder, "aligned_learned")]
    if not (len(raw) == len(equal) == len(learned)):
        raise InputError("%s: %d demonstrations, %d aligned with equal weights, %d with learned weights" %
                         (run.folder, len(raw), len(equal), len(learned)))
    w = read_csv(run.path("weights.csv"), ["t", "alpha", "beta"])
    events = read_csv(run.path("demos", "events.csv"), ["demo", "grasp", "pour_start", "pour_full", "upright"])
    ref_l = reference_index(learned, raw)
    ref_e = reference_index(equal, raw)
    if ref_l is not None and len(w) != len(learned[ref_l]):
        raise InputError("%s: %d rows, the reference demonstration has %d samples" % (w.path, len(w), len(learned[ref_l])))

    cmap = plt.get_cmap("viridis")
    colours = [cmap(i / max(1, len(raw) - 1)) for i in range(len(raw))]
    fig = plt.figure(figsize=(13, 8.6), constrained_layout=True)
    gs = fig.add_gridspec(3, 3, height_ratios=[1, 1, 0.8])
    sets = [(raw, "demonstrations, own clocks", None), (equal, "aligned by DTW, equal weights α = β = ½", ref_e),
            (learned, "aligned by DTW, learned weights α(t), β(t)", ref_l)]
    quantities = [("z", "height z [m]", lambda m: m[:, 3], 1000, "mm"),
                  ("tilt", "can tilt from vertical [deg]", lambda m: can_tilt_deg(m[:, 4:8]), 1, "deg")]
    axes = []
    for r, (qname, ylabel, fn, scale, unit) in enumerate(quantities):
        for c, (demos, title, ref) in enumerate(sets):
            ax = fig.add_subplot(gs[r, c], sharey=axes[r * 3] if c else None)
            axes.append(ax)
            values = [fn(m) for m in demos]
            for i, (m, v) in enumerate(zip(demos, values)):
                ax.plot(m[:, 0], v, color="k" if i == ref else colours[i], lw=1.8 if i == ref else 0.9,
                        label=("demonstration %d" % (i + 1)) if r == 1 and c == 0 else None, zorder=3 if i == ref else 2)
            if ref is not None:
                ax.plot([], [], color="k", lw=1.8, label="reference: demonstration %d" % (ref + 1))
            s = spread(values) * scale
            ax.set_title("%s\nspread %.1f %s" % (title, s, unit) if r == 0 else "spread %.1f %s" % (s, unit), fontsize=10)
            ax.set_xlabel("time [s]" if c == 0 else "time on the reference's clock [s]")
            if c == 0:
                ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
            if c > 0 and ref is not None:
                ax.legend(loc="upper left", fontsize=8)
    axes[3].legend(loc="center left", fontsize=7, ncol=2)
    ax = fig.add_subplot(gs[2, :])
    ax.plot(w["t"], w["alpha"], color="#1f77b4", lw=1.8, label="α(t), position weight")
    ax.plot(w["t"], w["beta"], color="#d62728", lw=1.8, label="β(t), orientation weight")
    ax.axhline(0.5, color="grey", ls=":", lw=1, label="equal weights (½)")
    if ref_l is not None:
        row = [i for i in range(len(events)) if int(events["demo"][i]) == ref_l + 1]
        if row:
            i = row[0]
            for name, label in (("grasp", "grasp"), ("pour_start", "pour starts"), ("pour_full", "fully tilted"),
                                ("upright", "upright")):
                ax.axvline(events[name][i], color="k", lw=0.8, ls="--")
                ax.text(events[name][i], 1.02, label, rotation=0, ha="center", va="bottom", fontsize=8,
                        transform=ax.get_xaxis_transform())
    ax.set_ylim(0, 1)
    ax.set_xlabel("time on the reference's clock [s]")
    ax.set_ylabel("weight in Eq. (1)")
    ax.set_title("learned DTW weights, Eq. (2)", fontsize=10, pad=14)
    ax.legend(loc="center left", fontsize=8)
    ax.grid(alpha=0.3)
    fig.suptitle("Fig. 5 — demonstrations before and after alignment", fontsize=13)
    return save(fig, os.path.join(out, "fig5_alignment.png"), dpi, compact)


def ellipse(ax, mean2, cov2, colour, n_sigma=1.0, lw=1.0, alpha=0.35):
    vals, vecs = np.linalg.eigh(cov2)
    vals = np.maximum(vals, 0)
    angle = math.degrees(math.atan2(vecs[1, 1], vecs[0, 1]))
    e = Ellipse(mean2, 2 * n_sigma * math.sqrt(vals[1]), 2 * n_sigma * math.sqrt(vals[0]), angle=angle,
                facecolor=colour, edgecolor=colour, alpha=alpha, lw=lw)
    ax.add_patch(e)
    ax.add_patch(Ellipse(mean2, e.width, e.height, angle=angle, facecolor="none", edgecolor=colour, lw=lw))


def fig6(run, out, dpi, compact):
    model = run.model
    frames = run.demo_frames
    learned = [read_pose(p) for p in demo_files(run.folder, "aligned_learned")]
    if len(frames) != len(learned):
        raise InputError("%s: frames of %d demonstrations, %d aligned demonstrations" %
                         (run.path("demos", "frames.csv"), len(frames), len(learned)))
    K, P, _ = model.means.shape
    if P != 3:
        raise InputError("%s: %d frames, expected 3 (base, can, bucket)" % (run.path("pick_and_pour.model"), P))
    tmax = max(float(np.max(m[:, 0])) for m in learned)
    norm = matplotlib.colors.Normalize(0, tmax)
    cmap = plt.get_cmap("plasma")
    fig, axes = plt.subplots(2, 5, figsize=(19, 7.6), constrained_layout=True)
    frame_names = ["base frame", "can frame", "bucket frame"]
    projections = [((1, 2), "x [m]", "y [m]"), ((1, 3), "x [m]", "z [m]")]
    order = np.argsort(model.means[:, 0, 0])
    for p in range(P):
        for r, (dims, xl, yl) in enumerate(projections):
            ax = axes[r, p]
            for d, m in zip(sorted(frames), learned):
                pf, qf = frames[d][p]
                R = quat_to_rot(qf)
                local = (m[:, 1:4] - pf) @ R  # R^T (x - p)
                ax.plot(local[:, dims[0] - 1], local[:, dims[1] - 1], color="0.6", lw=0.6, zorder=1)
            for k in order:
                mu = model.means[k, p]
                S = model.covs[k, p]
                i, j = dims
                ellipse(ax, mu[[i, j]], S[np.ix_([i, j], [i, j])], cmap(norm(mu[0])))
            ax.plot([], [], color="0.6", lw=0.6, label="aligned demonstrations")
            if p > 0:
                ax.plot(0, 0, "k+", ms=10, mew=1.5, label="frame origin")
            ax.set_aspect("equal", adjustable="datalim")
            ax.set_xlabel(xl + " (%s)" % frame_names[p].split()[0])
            ax.set_ylabel(yl)
            ax.set_title("%s, %s–%s" % (frame_names[p], xl[0], yl[0]), fontsize=10)
            ax.grid(alpha=0.3)
            if p == 1 and r == 0:
                ax.legend(loc="best", fontsize=8)
    for c, name in enumerate(["new_1", "new_2"]):
        g = read_csv(run.path("gmr", name + ".csv"), POSE_COLUMNS)
        fr = read_frames(run.path("gmr", "frames_%s.csv" % name))
        if 1 not in fr or len(fr[1]) != P:
            raise InputError("%s: expected %d frames of one placement" % (run.path("gmr", "frames_%s.csv" % name), P))
        mats = [frame_matrix(pf, qf) for pf, qf in fr[1]]
        mu, sigma = product_of_frames(model, mats)
        can, bucket = fr[1][1][0], fr[1][2][0]
        for r, (dims, xl, yl) in enumerate(projections):
            ax = axes[r, 3 + c]
            for k in order:
                i, j = dims
                ellipse(ax, mu[k, [i, j]], sigma[k][np.ix_([i, j], [i, j])], cmap(norm(mu[k, 0])))
            ax.plot(g[xl[0]], g[yl[0]], color="k", lw=1.6, label="GMR reproduction", zorder=4)
            if r == 0:
                ax.add_patch(Circle(can[:2], CAN_RADIUS, facecolor="none", edgecolor="#2ca02c", lw=1.5, label="can"))
                ax.add_patch(Circle(bucket[:2], BUCKET_RADIUS, facecolor="none", edgecolor="#8c564b", lw=1.5, label="bucket"))
            else:
                ax.add_patch(Rectangle((can[0] - CAN_RADIUS, can[2]), 2 * CAN_RADIUS, CAN_HEIGHT, facecolor="none",
                                       edgecolor="#2ca02c", lw=1.5, label="can"))
                ax.add_patch(Rectangle((bucket[0] - BUCKET_RADIUS, bucket[2]), 2 * BUCKET_RADIUS, BUCKET_HEIGHT,
                                       facecolor="none", edgecolor="#8c564b", lw=1.5, label="bucket"))
            ax.set_aspect("equal", adjustable="datalim")
            ax.set_xlabel(xl + " (world)")
            ax.set_ylabel(yl)
            ax.set_title("generalised, new placement %d, %s–%s" % (c + 1, xl[0], yl[0]), fontsize=10)
            ax.grid(alpha=0.3)
            ax.legend(loc="best", fontsize=8)
    sm = matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap)
    fig.colorbar(sm, ax=axes, shrink=0.6, label="component's mean time [s]")
    fig.suptitle("Fig. 6 — TP-GMM components (1σ ellipses, K = %d) in each task frame, and their product "
                 "for two new can and bucket placements (Eq. 4)" % K, fontsize=13)
    return save(fig, os.path.join(out, "fig6_components.png"), dpi, compact)


def reproduction_trial(run):
    """The trial of Fig. 7: a successful generalisation trial if the run has one."""
    return pick_trial(run, ["generalisation", "moving-bucket", "null-space", "crossing", "crowd"], False)


def fig7(run, out, dpi, compact, lam, choice):
    scen, trial, row = choice
    rows = run.cycles([(scen, "paper", trial)])[(scen, "paper", trial)]
    mean, cov = trial_tube(run, rows, row)
    t = rows["t"]
    x = tcp_of(rows)
    q = np.column_stack([rows[c] for c in ("qw", "qx", "qy", "qz")])
    q = q * np.sign(np.sum(q * mean[:, 3:7], axis=1))[:, None]
    sd = np.sqrt(np.maximum(np.diagonal(cov, axis1=1, axis2=2), 0))
    fig, axes = plt.subplots(3, 2, figsize=(13, 9), sharex=True, constrained_layout=True)
    ratios = []
    for i, name in enumerate("xyz"):
        ax = axes[i, 0]
        ax.fill_between(t, mean[:, i] - lam * sd[:, i], mean[:, i] + lam * sd[:, i], color="#aec7e8", label="±λσ tube (λ = %g)" % lam)
        ax.plot(t, mean[:, i], color="#1f77b4", lw=1.4, label="GMR mean")
        ax.plot(t, x[:, i], color="k", lw=0.9, ls="--", label="executed TCP")
        ax.set_ylabel("%s [m]" % name)
        ax.grid(alpha=0.3)
        ratios.append(np.abs(x[:, i] - mean[:, i]) / np.maximum(lam * sd[:, i], 1e-12))
        if i == 0:
            ax.legend(loc="best", fontsize=8)
    ax = axes[0, 1]
    qc = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728"]
    for j, name in enumerate(("qw", "qx", "qy", "qz")):
        m, s = mean[:, 3 + j], sd[:, 3 + j]
        ax.fill_between(t, m - lam * s, m + lam * s, color=qc[j], alpha=0.25)
        ax.plot(t, m, color=qc[j], lw=1.3, label=name)
        ax.plot(t, q[:, j], color="k", lw=0.8, ls="--")
    ax.plot([], [], color="k", lw=0.8, ls="--", label="executed")
    ax.set_ylabel("orientation quaternion [1]")
    ax.legend(loc="best", fontsize=8, ncol=3)
    ax.grid(alpha=0.3)
    ax = axes[1, 1]
    theta = quat_angle(q, mean[:, 3:7])
    s_theta = orientation_sigma(mean[:, 3:7], cov)
    ax.fill_between(t, 0, np.degrees(lam * s_theta), color="#c5b0d5", label="λσ_θ (tube)")
    ax.plot(t, np.degrees(theta), color="k", lw=0.9, label="executed: angle to the GMR orientation")
    ax.set_ylabel("orientation error [deg]")
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    ratios.append(theta / np.maximum(lam * s_theta, 1e-12))
    ax = axes[2, 1]
    ratio = np.max(np.vstack(ratios), axis=0)
    ax.plot(t, ratio, color="k", lw=1.0, label="executed: max over x, y, z, θ of |error| / λσ")
    ax.axhline(1, color="#d62728", lw=1.2, ls="--", label="tube boundary")
    ax.set_ylim(0, max(1.2, min(float(np.max(ratio)) * 1.05, 5)))
    ax.set_ylabel("tube ratio [1]")
    ax.set_xlabel("time [s]")
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    axes[2, 0].set_xlabel("time [s]")
    inside = float(np.mean(ratio <= 1)) * 100
    fig.suptitle("Fig. 7 — GMR of the learned task for the frames of %s trial %d and its ±λσ tube;\n"
                 "the paper's controller executing it is inside the tube %.1f %% of the time" % (scen, trial, inside), fontsize=12)
    return save(fig, os.path.join(out, "fig7_tube.png"), dpi, compact)


def shade_modes(ax, t, mode):
    """Background spans by the k table's row of each cycle."""
    mode = np.asarray(mode).astype(int)
    start = 0
    for i in range(1, len(t) + 1):
        if i == len(t) or mode[i] != mode[start]:
            end = t[i] if i < len(t) else t[-1]
            m = min(max(mode[start], 0), 3)
            ax.axvspan(t[start], end, color=MODE_COLOURS[m], lw=0, zorder=0)
            start = i


def avoidance_trial(run, scenario):
    order = [scenario] + [s for s in ("crossing", "null-space", "crowd") if s != scenario]
    return pick_trial(run, order, True)


def fig9(run, out, dpi, compact, lam, rho0, rho1, choice):
    scen, trial, row = choice
    wanted = [(scen, "paper", trial)]
    base_row = row_of(run, scen, "no-avoidance", trial)
    if base_row is not None:
        wanted.append((scen, "no-avoidance", trial))
    cyc = run.cycles(wanted)
    rows = cyc[(scen, "paper", trial)]
    check_fk(rows, run.path("cycles.csv"))
    mean, cov = trial_tube(run, rows, row)
    t = rows["t"]
    x = tcp_of(rows)
    sd = np.sqrt(np.maximum(np.diagonal(cov, axis1=1, axis2=2), 0))
    centres, radii = obstacles_of(rows)
    esf = rows["esf_min"]
    fig = plt.figure(figsize=(14, 7.5), constrained_layout=True)
    gs = fig.add_gridspec(2, 2, width_ratios=[1.1, 1])
    ax = fig.add_subplot(gs[:, 0])
    step = max(1, len(t) // 600)
    boxes = [Rectangle((mean[i, 0] - lam * sd[i, 0], mean[i, 1] - lam * sd[i, 1]), 2 * lam * sd[i, 0], 2 * lam * sd[i, 1])
             for i in range(0, len(t), step)]
    ax.add_collection(PatchCollection(boxes, facecolor="#c6dbef", edgecolor="none", zorder=0))
    band = Patch(facecolor="#c6dbef", label="allowed band ±λσ (λ = %g)" % lam)
    ax.plot(mean[:, 0], mean[:, 1], color="#1f77b4", lw=1.0, ls=":", label="GMR target")
    if base_row is not None:
        b = tcp_of(cyc[(scen, "no-avoidance", trial)])
        ax.plot(b[:, 0], b[:, 1], color="0.45", lw=1.0, ls="--", label="end effector, no avoidance")
    ax.plot(x[:, 0], x[:, 1], color="k", lw=1.6, label="end effector, paper's controller")
    finite = np.isfinite(esf)
    i_min = int(np.nanargmin(np.where(finite, esf, np.nan))) if finite.any() else None
    can0 = (rows["can_x"][0], rows["can_y"][0])
    for j in range(centres.shape[1]):
        c = centres[:, j]
        ok = np.isfinite(c[:, 0])
        ax.plot(c[ok, 0], c[ok, 1], color="#d62728", lw=1.2, label="obstacle centre" if j == 0 else None)
        if ok.sum() > 2:
            k = np.flatnonzero(ok)
            mid = k[len(k) // 2]
            nxt = k[min(len(k) - 1, len(k) // 2 + max(1, len(k) // 50))]
            ax.annotate("", xy=c[nxt, :2], xytext=c[mid, :2], arrowprops=dict(arrowstyle="->", color="#d62728", lw=1.5))
        if i_min is not None and np.isfinite(radii[i_min, j]):
            ax.add_patch(Circle(c[i_min, :2], radii[i_min, j], facecolor="#d62728", alpha=0.3, edgecolor="#d62728",
                                label="obstacle at ESF_min (t = %.2f s)" % t[i_min] if j == 0 else None))
    if i_min is not None:
        ax.plot(*x[i_min, :2], "o", color="k", ms=6, label="end effector at ESF_min")
        # The arm (capsules) and the carried can at that instant, seen from above.
        q_min = np.array([[rows["q%d" % k][i_min] for k in range(1, 8)]])
        for n, (a, b, r) in enumerate(yumi_capsules(yumi_frames(q_min)[0])):
            ax.add_patch(Polygon(outline_xy([a, b], r), closed=True, facecolor="0.6", alpha=0.15, edgecolor="0.5", lw=0.5,
                                 zorder=0.5, label="arm at ESF_min, from above" if n == 0 else None))
        can_i = np.array([rows["can_x"][i_min], rows["can_y"][i_min], rows["can_z"][i_min]])
        if np.linalg.norm(can_i - [can0[0], can0[1], can_i[2]]) > 1e-3:
            axis = quat_to_rot(np.array([rows[c][i_min] for c in ("qw", "qx", "qy", "qz")]))[:, 1]
            ax.add_patch(Polygon(outline_xy([can_i - axis * CAN_HEIGHT / 2, can_i + axis * CAN_HEIGHT / 2], CAN_RADIUS, axis),
                                 closed=True, facecolor="#2ca02c", alpha=0.3, edgecolor="#2ca02c", lw=0.8, zorder=1,
                                 label="carried can at ESF_min"))
    ax.add_patch(Circle(can0, CAN_RADIUS, facecolor="none", edgecolor="#2ca02c", lw=1.3, label="can (start)"))
    ax.add_patch(Circle((rows["bucket_x"][0], rows["bucket_y"][0]), BUCKET_RADIUS, facecolor="none", edgecolor="#8c564b",
                        lw=1.3, label="bucket"))
    lo = np.nanmin(np.vstack([x[:, :2], mean[:, :2]]), axis=0) - 0.12
    hi = np.nanmax(np.vstack([x[:, :2], mean[:, :2]]), axis=0) + 0.12
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    # Where both were at the same instants: the whole seconds around the smallest ESF_min.
    if i_min is not None:
        ticks = [s for s in range(int(math.ceil(t[0])), int(t[-1]) + 1) if abs(s - t[i_min]) <= 2.5]
        for n, sec in enumerate(ticks):
            i = min(int(np.searchsorted(t, sec)), len(t) - 1)
            ax.plot(*x[i, :2], "o", color="k", ms=3, label="same instants (whole seconds)" if n == 0 else None)
            ax.annotate("%d s" % sec, x[i, :2], xytext=(4, 4), textcoords="offset points", fontsize=7)
            for j in range(centres.shape[1]):
                c = centres[i, j]
                if np.all(np.isfinite(c[:2])) and lo[0] <= c[0] <= hi[0] and lo[1] <= c[1] <= hi[1]:
                    ax.plot(*c[:2], "o", color="#d62728", ms=3)
                    ax.annotate("%d s" % sec, c[:2], xytext=(4, -9), textcoords="offset points", fontsize=7, color="#d62728")
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("paths in the x–y plane", fontsize=10)
    handles, _ = ax.get_legend_handles_labels()
    ax.legend(handles=[band] + handles, loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=2, fontsize=8)
    ax.grid(alpha=0.3)

    ax1 = fig.add_subplot(gs[0, 1])
    shade_modes(ax1, t, rows["mode"])
    ax1.plot(t, np.where(finite, esf, np.nan), color="k", lw=1.2, label="ESF_min")
    ax1.plot(t, np.where(np.isfinite(rows["clearance"]), rows["clearance"], np.nan), color="#9467bd", lw=1.0, ls="--",
             label="clearance (geometric)")
    ax1.axhline(rho0, color="#2ca02c", ls=":", lw=1.2, label="ρ0 = %g m" % rho0)
    ax1.axhline(rho1, color="#ff7f0e", ls=":", lw=1.2, label="ρ1 = %g m" % rho1)
    ax1.axhline(0, color="#d62728", ls="-", lw=0.8)
    top = max(0.5, rho0 * 1.6)
    ax1.set_ylim(min(-0.02, float(np.nanmin(np.where(finite, esf, np.nan))) - 0.02) if finite.any() else -0.02, top)
    ax1.set_ylabel("ESF_min, clearance [m]")
    ax1.set_title("elementary safety field (values above %.2g m clipped)" % top, fontsize=10)
    ax1.legend(loc="lower right", fontsize=8)
    ax1.grid(alpha=0.3)
    ax2 = fig.add_subplot(gs[1, 1], sharex=ax1)
    shade_modes(ax2, t, rows["mode"])
    ax2.plot(t, rows["k"], color="k", lw=1.4, label="k of Eq. (15)")
    ax2.set_ylim(-0.05, 1.08)
    ax2.set_xlabel("time [s]")
    ax2.set_ylabel("k [1]")
    handles = [Patch(facecolor=MODE_COLOURS[m], edgecolor="0.6", label=MODE_NAMES[m]) for m in range(4)]
    ax2.legend(handles=[ax2.lines[0]] + handles, loc="lower left", fontsize=8, title="row of the k table", title_fontsize=8)
    ax2.set_title("k over time, background: the active row of the k table", fontsize=10)
    ax2.grid(alpha=0.3)
    tr = run.trials
    fig.suptitle("Fig. 9 — %s trial %d, paper's controller: %s, min clearance %.3f m" %
                 (scen, trial, "success" if tr["success"][row] == 1 else "failed", tr["min_clearance"][row]), fontsize=12)
    return save(fig, os.path.join(out, "fig9_avoidance.png"), dpi, compact)


def fig_speed(run, out, dpi, compact):
    """The program's success-against-speed table (table.md) as bars: crossing and crowd trials by their
    fastest obstacle's speed, per controller."""
    tr = run.trials
    fig, axes = plt.subplots(1, 3, figsize=(16, 5.2), constrained_layout=True)
    obstacle = [i for i in range(len(tr)) if tr["scenario"][i] in ("crossing", "crowd")]
    controllers = [c for c in CONTROLLERS if any(tr["controller"][i] == c for i in obstacle)]
    width = 0.8 / max(1, len(controllers))
    for ci, c in enumerate(controllers):
        succ, contact, med, mins, ns = [], [], [], [], []
        for lo, hi, _ in SPEED_BINS:
            sel = [i for i in obstacle if tr["controller"][i] == c and lo < tr["max_speed"][i] <= hi]
            ns.append(len(sel))
            succ.append(100 * np.mean([tr["success"][i] for i in sel]) if sel else np.nan)
            contact.append(100 * np.mean([1 - tr["clearance_ok"][i] for i in sel]) if sel else np.nan)
            cl = np.array([tr["min_clearance"][i] for i in sel])
            med.append(float(np.median(cl)) if sel else np.nan)
            mins.append(float(np.min(cl)) if sel else np.nan)
        xs = np.arange(len(SPEED_BINS)) + (ci - (len(controllers) - 1) / 2) * width
        counts = ns  # the same trials for every controller
        for ax, values in ((axes[0], succ), (axes[1], contact)):
            ax.bar(xs, np.nan_to_num(values), width, color=CONTROLLER_COLOURS[c], label=c)
        axes[2].bar(xs, np.nan_to_num(med), width, color=CONTROLLER_COLOURS[c], label="%s: median" % c)
        axes[2].plot(xs, mins, "v", color="k", ms=5, label="smallest of a bin" if ci == 0 else None)
    for ax in axes:
        ax.set_xticks(np.arange(len(SPEED_BINS)))
        ax.set_xticklabels(["%s\n%d trials" % (b[2], n) for b, n in zip(SPEED_BINS, counts if controllers else [0] * 4)])
        ax.set_xlabel("fastest obstacle speed [m/s]")
        ax.grid(alpha=0.3, axis="y")
    for ax, label, title in ((axes[0], "successful trials [%]", "success (grasp, upright, pour, no contact)"),
                             (axes[1], "trials with a contact [%]", "collisions (clearance ever ≤ 0)")):
        ax.set_ylabel(label)
        ax.set_ylim(0, 115)
        ax.set_title(title, fontsize=10)
        ax.legend(loc="upper center", fontsize=8, ncol=3)
    axes[2].axhline(0, color="#d62728", lw=1, label="contact")
    lo, hi = axes[2].get_ylim()
    axes[2].set_ylim(min(lo, -0.01), max(hi, 0.05))
    axes[2].set_ylabel("minimum clearance of a trial [m]")
    axes[2].set_title("clearance of the arm and the can to the obstacles", fontsize=10)
    axes[2].legend(loc="upper center", bbox_to_anchor=(0.5, -0.24), ncol=3, fontsize=8)
    if not obstacle:
        for ax in axes:
            ax.text(0.5, 0.5, "no crossing or crowd trials in this run", ha="center", va="center", transform=ax.transAxes)
    fig.suptitle("Success and clearance against obstacle speed (crossing and crowd scenarios, %d trials per controller)" %
                 (len(obstacle) // max(1, len(controllers))), fontsize=12)
    return save(fig, os.path.join(out, "success_vs_speed.png"), dpi, compact)


# --------------------------------------------------------------------------------------------- animation


def capsule_mesh(a, b, r, n=12, rings=3):
    """Surface of a capsule (segment a-b swept by r) as X, Y, Z grids."""
    u = b - a
    L = float(np.linalg.norm(u))
    u = u / L if L > 0 else np.array([0, 0, 1.0])
    e1 = np.cross(u, [1.0, 0, 0] if abs(u[0]) < 0.9 else [0, 1.0, 0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(u, e1)
    phi = np.concatenate([np.linspace(-math.pi / 2, 0, rings + 1), np.linspace(0, math.pi / 2, rings + 1)])
    s = r * np.sin(phi) + np.concatenate([np.zeros(rings + 1), np.full(rings + 1, L)])
    rho = r * np.cos(phi)
    th = np.linspace(0, 2 * math.pi, n + 1)
    P = a[None, None, :] + s[:, None, None] * u + rho[:, None, None] * (np.cos(th)[None, :, None] * e1 + np.sin(th)[None, :, None] * e2)
    return P[..., 0], P[..., 1], P[..., 2]


def sphere_mesh(c, r, n=12):
    u = np.linspace(0, 2 * math.pi, n + 1)
    v = np.linspace(0, math.pi, n // 2 + 1)
    return (c[0] + r * np.outer(np.sin(v), np.cos(u)), c[1] + r * np.outer(np.sin(v), np.sin(u)),
            c[2] + r * np.outer(np.cos(v), np.ones_like(u)))


def cylinder_mesh(bottom, axis, radius, height, n=16):
    axis = axis / np.linalg.norm(axis)
    e1 = np.cross(axis, [1.0, 0, 0] if abs(axis[0]) < 0.9 else [0, 1.0, 0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    th = np.linspace(0, 2 * math.pi, n + 1)
    s = np.array([0.0, height])
    P = bottom[None, None, :] + s[:, None, None] * axis + radius * (np.cos(th)[None, :, None] * e1 + np.sin(th)[None, :, None] * e2)
    return P[..., 0], P[..., 1], P[..., 2]


def closest_points(a, b, c):
    """The point of segment a-b nearest to c."""
    ab = b - a
    L2 = float(ab @ ab)
    s = 0.0 if L2 == 0 else min(1.0, max(0.0, float((c - a) @ ab) / L2))
    return a + s * ab


def gap_view(T, centres, radii, default=(25.0, 20.0)):
    """A camera (elevation, azimuth in degrees) that sees the gap between the arm and its nearest obstacle
    broadside: the default front view turned until its line of sight is perpendicular to the gap."""
    best = None
    for a, b, r in yumi_capsules(T):
        for c, rc in zip(centres, radii):
            if np.all(np.isfinite(c)) and np.isfinite(rc):
                p = closest_points(a, b, c)
                d = np.linalg.norm(c - p) - r - rc
                if best is None or d < best[0]:
                    best = (d, c - p)
    if best is None or np.linalg.norm(best[1]) == 0:
        return default
    g = best[1] / np.linalg.norm(best[1])
    el, az = np.radians(default)
    v0 = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    v = v0 - (v0 @ g) * g
    if np.linalg.norm(v) < 1e-6:
        return default
    v /= np.linalg.norm(v)
    elev = math.degrees(math.asin(max(-1.0, min(1.0, v[2]))))
    elev = max(15.0, min(60.0, elev))  # keep the table in view
    return elev, math.degrees(math.atan2(v[1], v[0]))


def animate(run, out, choice, seconds, fps, size, dpi, max_frames, view, rho0):
    scen, trial, row = choice
    path = run.path("cycles.csv")
    rows = run.cycles([(scen, "paper", trial)])[(scen, "paper", trial)]
    check_fk(rows, path)
    t = rows["t"]
    q = np.column_stack([rows["q%d" % i] for i in range(1, 8)])
    x = tcp_of(rows)
    quat = np.column_stack([rows[c] for c in ("qw", "qx", "qy", "qz")])
    centres, radii = obstacles_of(rows)
    can = np.column_stack([rows["can_x"], rows["can_y"], rows["can_z"]])
    bucket = np.column_stack([rows["bucket_x"], rows["bucket_y"], rows["bucket_z"]])
    esf, k, mode = rows["esf_min"], rows["k"], rows["mode"].astype(int)
    clearance = rows["clearance"]

    # The window: the avoidance around the smallest ESF_min (the cycles with ESF_min <= rho0 there, 0.4 s
    # either side), at most `seconds` long; `max_frames` frames spread over it (slow motion when it is short).
    finite = np.isfinite(esf)
    if finite.any():
        c = int(np.nanargmin(np.where(finite, esf, np.nan)))
        a = b = c
        while a > 0 and esf[a - 1] <= rho0:
            a -= 1
        while b + 1 < len(t) and esf[b + 1] <= rho0:
            b += 1
        t0, t1 = t[a] - 0.4, t[b] + 0.4
        if t1 - t0 > seconds:
            t0, t1 = t[c] - seconds / 2, t[c] + seconds / 2
        centre_t = t[c]
    else:
        centre_t = 0.5 * (t[0] + t[-1])
        t0, t1 = centre_t - seconds / 2, centre_t + seconds / 2
    t0, t1 = max(t[0], t0), min(t[-1], t1)
    idx = np.unique(np.searchsorted(t, np.linspace(t0, t1, max(2, max_frames))).clip(0, len(t) - 1))
    playback = (t[idx[-1]] - t[idx[0]]) / max(1, len(idx) - 1) * fps  # simulated seconds per GIF second
    T = yumi_frames(q[idx])

    # The can is in the gripper once it has moved, or where the gripper holds it (its centre on the tool's
    # y axis, CAN_HEIGHT/2 - GRASP_HEIGHT from the TCP): at the grasp instant it has not moved yet.
    R_tool = quat_to_rot(quat)
    held_at = x + (CAN_HEIGHT / 2 - GRASP_HEIGHT) * R_tool[:, :, 1]
    moved = np.linalg.norm(can - can[0], axis=1) > 1e-3
    held = moved | (np.linalg.norm(can - held_at, axis=1) < 2e-3)

    # The arm's capsules (and the carried can's cylinder) against the program's own clearance.
    for j, i in enumerate(idx):
        if not np.isfinite(clearance[i]) or centres.shape[1] == 0:
            continue
        spheres = [(centres[i, m], radii[i, m]) for m in range(centres.shape[1]) if np.isfinite(radii[i, m])]
        d_arm = min(segment_point_distance(a, b, c) - r - rc for a, b, r in yumi_capsules(T[j]) for c, rc in spheres)
        options = [d_arm]
        if held[i]:
            axis = R_tool[i, :, 1]
            d_can = min(cylinder_point_distance(can[i] - axis * CAN_HEIGHT / 2, axis, CAN_HEIGHT, CAN_RADIUS, c) - rc
                        for c, rc in spheres)
            options = [min(d_arm, d_can)] if moved[i] else [d_arm, min(d_arm, d_can)]
        if min(abs(d - clearance[i]) for d in options) > 1e-4:
            raise InputError("%s: the capsules of include/rlfd/robot/yumi.hpp give clearance %.4g m at t = %g s, "
                             "the file says %.4g m" % (path, options[-1], t[i], clearance[i]))

    # The view: the arm, the can and the bucket over the window (obstacles waiting far away are left out).
    joints = T[:, 1:, :3, 3]
    boxes = [joints.reshape(-1, 3), x[idx], can[idx], bucket[idx] + [0, 0, BUCKET_HEIGHT]]
    near = []  # obstacle spheres within 0.1 m of the arm's capsules
    for j, i in enumerate(idx):
        caps = yumi_capsules(T[j])
        for m in range(centres.shape[1]):
            c = centres[i, m]
            if np.all(np.isfinite(c)) and min(segment_point_distance(a, b, c) - r for a, b, r in caps) - radii[i, m] < 0.1:
                near.append(c + radii[i, m])
                near.append(c - radii[i, m])
    allp = np.vstack(boxes + ([np.array(near)] if near else []))
    lo = np.minimum(allp.min(axis=0), [np.inf, np.inf, run.table_z]) - 0.12
    hi = allp.max(axis=0) + 0.12
    span = float(np.max(hi - lo))
    mid = 0.5 * (lo + hi)
    lim = [(mid[i] - span / 2, mid[i] + span / 2) for i in range(3)]
    lim[2] = (run.table_z, run.table_z + span)
    box_lo = np.array([l[0] for l in lim])
    box_hi = np.array([l[1] for l in lim])

    def inside(p, r=0.0):
        return bool(np.all(p - r >= box_lo) and np.all(p + r <= box_hi))

    if view is None:
        view = gap_view(T[int(np.argmin(np.abs(t[idx] - centre_t)))], centres[np.searchsorted(t, centre_t).clip(0, len(t) - 1)],
                        radii[np.searchsorted(t, centre_t).clip(0, len(t) - 1)])
    fig = plt.figure(figsize=size)
    ax = fig.add_subplot(111, projection="3d")
    fig.subplots_adjust(0, 0, 1, 1)
    link_colour = "#dde2ea"

    def draw(j):
        i = idx[j]
        ax.cla()
        ax.set_xlim(*lim[0])
        ax.set_ylim(*lim[1])
        ax.set_zlim(*lim[2])
        try:
            ax.set_box_aspect((1, 1, 1))
        except AttributeError:
            pass
        ax.view_init(elev=view[0], azim=view[1])
        ax.set_xlabel("x [m]", fontsize=7, labelpad=-6)
        ax.set_ylabel("y [m]", fontsize=7, labelpad=-6)
        ax.set_zlabel("z [m]", fontsize=7, labelpad=-6)
        ax.tick_params(labelsize=6, pad=-3)
        gx, gy = np.meshgrid(np.linspace(*lim[0], 2), np.linspace(*lim[1], 2))
        ax.plot_surface(gx, gy, np.full_like(gx, run.table_z), color="#efe6d6", alpha=0.5, shade=False)
        for a, b, r in yumi_capsules(T[j]):
            ax.plot_surface(*capsule_mesh(a, b, r), color=link_colour, shade=True, linewidth=0, alpha=0.95)
        R = quat_to_rot(quat[i])
        if held[i]:
            axis = R[:, 1]
        else:
            axis = np.array([0, 0, 1.0])
        ax.plot_surface(*cylinder_mesh(can[i] - axis * CAN_HEIGHT / 2, axis, CAN_RADIUS, CAN_HEIGHT), color="#2ca02c", shade=True,
                        linewidth=0)
        ax.plot_wireframe(*cylinder_mesh(bucket[i], np.array([0, 0, 1.0]), BUCKET_RADIUS, BUCKET_HEIGHT, n=24), color="#8c564b",
                          linewidth=0.8)
        for m in range(centres.shape[1]):
            if np.isfinite(radii[i, m]) and inside(centres[i, m], radii[i, m]):
                ax.plot_surface(*sphere_mesh(centres[i, m], radii[i, m]), color="#d62728", shade=True, linewidth=0)
            trail = centres[idx[0]:i + 1, m]
            trail = trail[[np.isfinite(p[0]) and inside(p) for p in trail]]
            if len(trail) > 1:
                ax.plot(*trail.T, color="#d62728", lw=0.8, alpha=0.7)
        ax.plot(*x[:i + 1].T, color="k", lw=1.0)
        e = esf[i]
        cl = clearance[i]
        ax.text2D(0.02, 0.97, "%s trial %d, paper's controller\nt = %5.2f s  (×%.2g speed)\nESF_min = %s, clearance %s\n"
                  "k = %.2f   (%s)" %
                  (scen, trial, t[i], playback, ("%.3f m" % e) if np.isfinite(e) else "∞", ("%.3f m" % cl) if np.isfinite(cl) else "∞",
                   k[i],
                   MODE_SHORT[min(max(mode[i], 0), 3)]), transform=ax.transAxes, fontsize=8, va="top", family="monospace",
                  bbox=dict(facecolor="white", alpha=0.8, edgecolor="0.7"))
        return []

    anim = animation.FuncAnimation(fig, draw, frames=len(idx), interval=1000.0 / fps, blit=False)
    target = os.path.join(out, "avoidance.gif")
    anim.save(target, writer=animation.PillowWriter(fps=fps), dpi=dpi)
    plt.close(fig)
    return target


# ------------------------------------------------------------------------------------------------- main


def parse_args(argv):
    ap = argparse.ArgumentParser(prog="plot_figures.py", description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", help="the --out folder of rlfd_pick_and_pour")
    ap.add_argument("--out", help="output folder (default RUN/figures)")
    ap.add_argument("--only", default=",".join(FIGURE_NAMES),
                    help="a comma list of the figures to make: %s (default all; fig7, fig9 and gif need "
                         "cycles.csv)" % ", ".join(FIGURE_NAMES))
    ap.add_argument("--dpi", type=float, default=110, help="PNG resolution (default 110)")
    ap.add_argument("--compact", action="store_true", help="write palette PNGs (smaller files, for docs)")
    ap.add_argument("--scenario", default="crossing", choices=["crossing", "null-space", "crowd"],
                    help="scenario of Fig. 9 and the animation (default crossing)")
    ap.add_argument("--trial", type=int, help="trial of that scenario (default: a successful one that the "
                                              "no-avoidance baseline came closest to hitting)")
    ap.add_argument("--gif-seconds", type=float, default=4.0,
                    help="the animated span: the avoidance around the smallest ESF_min, at most this long [s] (default 4)")
    ap.add_argument("--gif-fps", type=float, default=10.0, help="GIF frames per second (default 10)")
    ap.add_argument("--gif-frames", type=int, default=40, help="GIF frames, spread over the span (default 40)")
    ap.add_argument("--gif-size", default="5.2x4.4", help="GIF size in inches, WxH (default 5.2x4.4)")
    ap.add_argument("--gif-dpi", type=float, default=90, help="GIF resolution (default 90)")
    ap.add_argument("--gif-view", default="auto", help="GIF camera elevation and azimuth [deg], e.g. 22,30 "
                                                       "(default auto: from the obstacle's side of the arm)")
    ap.add_argument("--rho0", type=float, default=0.3, help="ρ0 of the k table [m] (default 0.3, the paper's)")
    ap.add_argument("--rho1", type=float, default=0.2, help="ρ1 of the k table [m] (default 0.2)")
    ap.add_argument("--lambda", dest="lam", type=float, default=1.0, help="λ of the tube (default 1)")
    a = ap.parse_args(argv)
    a.only = [n.strip() for n in a.only.split(",") if n.strip()]
    unknown = [n for n in a.only if n not in FIGURE_NAMES]
    if unknown or not a.only:
        ap.error("--only: unknown figure '%s' (%s)" % (unknown[0] if unknown else "", ", ".join(FIGURE_NAMES)))
    try:
        w, h = (float(v) for v in a.gif_size.lower().split("x"))
        a.gif_size = (w, h)
    except ValueError:
        ap.error("--gif-size: expected WxH in inches, e.g. 5.2x4.4")
    try:
        a.gif_view = None if a.gif_view == "auto" else tuple(float(v) for v in a.gif_view.split(","))
        if a.gif_view is not None and len(a.gif_view) != 2:
            raise ValueError
    except ValueError:
        ap.error("--gif-view: expected ELEVATION,AZIMUTH in degrees, e.g. 22,30")
    return a


def main(argv=None):
    a = parse_args(sys.argv[1:] if argv is None else argv)
    try:
        run = Run(a.run)
        out = a.out or os.path.join(a.run, "figures")
        os.makedirs(out, exist_ok=True)
        only = a.only
        written = []
        if "fig5" in only:
            written.append(fig5(run, out, a.dpi, a.compact))
        if "fig6" in only:
            written.append(fig6(run, out, a.dpi, a.compact))
        keys = []
        if "fig7" in only:
            reproduction = reproduction_trial(run)
            keys.append((reproduction[0], "paper", reproduction[1]))
        if "fig9" in only or "gif" in only:
            if a.trial is None:
                choice = avoidance_trial(run, a.scenario)
            else:
                r = row_of(run, a.scenario, "paper", a.trial)
                if r is None:
                    raise InputError("%s: no trial %d of %s with the paper's controller" % (run.path("trials.csv"), a.trial, a.scenario))
                choice = (a.scenario, a.trial, r)
            keys.append((choice[0], "paper", choice[1]))
            if "fig9" in only and row_of(run, choice[0], "no-avoidance", choice[1]) is not None:
                keys.append((choice[0], "no-avoidance", choice[1]))
        if keys:
            run.cycles(keys)  # one pass over cycles.csv
        if "fig7" in only:
            written.append(fig7(run, out, a.dpi, a.compact, a.lam, reproduction))
        if "fig9" in only:
            written.append(fig9(run, out, a.dpi, a.compact, a.lam, a.rho0, a.rho1, choice))
        if "speed" in only:
            written.append(fig_speed(run, out, a.dpi, a.compact))
        if "gif" in only:
            written.append(animate(run, out, choice, a.gif_seconds, a.gif_fps, a.gif_size, a.gif_dpi, a.gif_frames, a.gif_view, a.rho0))
    except InputError as e:
        sys.stderr.write("%s: %s\n" % (PROG, e))
        return 1
    for p in written:
        print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
