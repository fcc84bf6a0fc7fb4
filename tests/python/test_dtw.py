"""DTW: against a plain NumPy recursion (cost and path, with and without a band, Euclidean and the pose cost of
Eq. 1), against the `rlfd` tool (the same code path, bit for bit: dtw, dtw --pose, align = learn_dtw_weights),
the reference choice against the NumPy pairwise costs, and bad input."""

import os

import numpy as np
import pytest

import rlfd
from conftest import read_csv, write_csv


def numpy_dtw(cost, band=None):
    """D(i,j) = c(i,j) + min(D(i-1,j-1), D(i-1,j), D(i,j-1)); ties: diagonal, then (i-1,j), then (i,j-1)."""
    n, m = cost.shape
    w = None if band is None else max(band, abs(n - m))
    acc = np.full((n, m), np.inf)
    step = np.zeros((n, m), dtype=int)
    for i in range(n):
        for j in range(m):
            if w is not None and abs(i - j) > w:
                continue
            if i == 0 and j == 0:
                acc[i, j] = cost[0, 0]
                continue
            best, which = np.inf, -1
            for k, (a, b) in enumerate(((i - 1, j - 1), (i - 1, j), (i, j - 1))):
                if a >= 0 and b >= 0 and acc[a, b] < best:
                    best, which = acc[a, b], k
            acc[i, j] = cost[i, j] + best
            step[i, j] = which
    path = [(n - 1, m - 1)]
    i, j = n - 1, m - 1
    while (i, j) != (0, 0):
        k = step[i, j]
        i, j = (i - 1, j - 1) if k == 0 else ((i - 1, j) if k == 1 else (i, j - 1))
        path.append((i, j))
    return acc[-1, -1], np.array(path[::-1])


def euclidean_cost(a, b, w=None):
    w = np.ones(a.shape[1]) if w is None else np.asarray(w)
    return np.sqrt(((a[:, None, :] - b[None, :, :]) ** 2 * w).sum(axis=2))


def quat_from_axis_angle(axis, angle):
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])


def pose_demo(n, warp, seed):
    """A pose sequence [t, x, y, z, qw, qx, qy, qz]: a curve and a turn, on a warped clock."""
    rng = np.random.default_rng(seed)
    s = np.linspace(0, 1, n) ** warp
    p = np.column_stack([np.sin(3 * s), np.cos(2 * s), s ** 2]) + rng.normal(0, 0.01, (n, 3))
    q = np.array([quat_from_axis_angle([0.3, 1.0, 0.2], 1.5 * si + rng.normal(0, 0.01)) for si in s])
    q[::7] *= -1.0  # the sign of a quaternion is not the rotation
    return np.column_stack([np.linspace(0, 2.0 + seed * 0.1, n), p, q])


def pose_cost(a, b, alpha, beta):
    dp = np.linalg.norm(a[:, None, 1:4] - b[None, :, 1:4], axis=2)
    qa, qb = a[:, None, 4:8], b[None, :, 4:8]
    s = np.sign(np.einsum("ijk,ijk->ij", qa, qb))[:, :, None]
    theta = 4 * np.arctan2(np.linalg.norm(qa - s * qb, axis=2), np.linalg.norm(qa + s * qb, axis=2))
    return alpha[:, None] * dp + beta[:, None] * theta


@pytest.mark.parametrize("band", [None, 3, 15])
def test_dtw_matches_a_numpy_recursion(band):
    rng = np.random.default_rng(4)
    a = np.cumsum(rng.normal(size=(40, 3)), axis=0)
    b = np.cumsum(rng.normal(size=(47, 3)), axis=0)
    w = [1.0, 0.5, 2.0]
    cost, path = numpy_dtw(euclidean_cost(a, b, w), band)
    r = rlfd.dtw(a, b, weights=w, band=band)
    assert r.cost == pytest.approx(cost, rel=1e-12)
    assert np.array_equal(r.path, path)


def test_dtw_pose_matches_a_numpy_recursion():
    a, b = pose_demo(30, 1.0, 1), pose_demo(36, 1.4, 2)
    alpha = np.linspace(0.2, 0.8, 30)
    cost, path = numpy_dtw(pose_cost(a, b, alpha, 1 - alpha))
    r = rlfd.dtw_pose(a, b, alpha=alpha, beta=1 - alpha)
    assert r.cost == pytest.approx(cost, rel=1e-6)
    assert np.array_equal(r.path, path)


def test_dtw_matches_the_cli_bit_for_bit(cli, tmp_path):
    data = os.environ.get("RLFD_TEST_DATA_DIR", "")
    a = read_csv(os.path.join(data, "lasa", "CShape_demo1.csv"))[1]
    b = read_csv(os.path.join(data, "lasa", "CShape_demo2.csv"))[1]
    out = cli("dtw", os.path.join(data, "lasa", "CShape_demo1.csv"), os.path.join(data, "lasa", "CShape_demo2.csv"),
              "--band", 100, "--weights", "0,1,1", "--path", tmp_path / "path.csv")
    r = rlfd.dtw(np.ascontiguousarray(a), np.ascontiguousarray(b), weights=[0, 1, 1], band=100)
    assert r.cost == float(out["cost"][0])
    assert np.array_equal(r.path, read_csv(tmp_path / "path.csv")[1].astype(int))

    pa, pb = pose_demo(50, 1.0, 3), pose_demo(44, 0.7, 4)
    write_csv(tmp_path / "a.csv", ["t", "x", "y", "z", "qw", "qx", "qy", "qz"], pa)
    write_csv(tmp_path / "b.csv", ["t", "x", "y", "z", "qw", "qx", "qy", "qz"], pb)
    out = cli("dtw", tmp_path / "a.csv", tmp_path / "b.csv", "--pose")
    assert rlfd.dtw_pose(pa, pb).cost == float(out["cost"][0])


def test_learn_dtw_weights_matches_the_cli_bit_for_bit(cli, tmp_path):
    demos = [pose_demo(40 + 3 * k, 0.8 + 0.15 * k, k) for k in range(4)]
    files = []
    for k, d in enumerate(demos):
        files.append(tmp_path / ("demo_%d.csv" % k))
        write_csv(files[-1], ["t", "x", "y", "z", "qw", "qx", "qy", "qz"], d)
    out = cli("align", "--out", tmp_path / "aligned", *files)
    r = rlfd.learn_dtw_weights(demos)
    assert r.reference == int(out["reference"][0]) - 1
    assert r.iterations == int(out["iterations"][0])
    assert r.status == out["status"][0]
    for k in range(len(demos)):
        assert r.similarity[k] == float(out["similarity_%d" % (k + 1)][0])
        assert np.array_equal(r.aligned[k], read_csv(tmp_path / "aligned" / ("aligned_%d.csv" % (k + 1)))[1])
    weights = read_csv(tmp_path / "aligned" / "weights.csv")[1]
    assert np.array_equal(r.alpha, weights[:, 1]) and np.array_equal(r.beta, weights[:, 2])
    assert np.allclose(r.alpha + r.beta, 1.0)
    # Everything but the history comes from the final weights: the reference is Eq. (3)'s choice with them.
    assert len(r.history) == r.iterations and r.reference == int(np.argmin(r.similarity))


def test_reference_choice_and_alignment_match_numpy():
    demos = [pose_demo(25 + 2 * k, 0.9 + 0.1 * k, k) for k in range(4)]
    half = [np.full(len(d), 0.5) for d in demos]
    choice = rlfd.select_reference_pose(demos)
    pairwise = np.array([[numpy_dtw(pose_cost(a, b, h, h))[0] for b in demos] for a, h in zip(demos, half)])
    assert np.allclose(choice.pairwise, pairwise, rtol=1e-6)
    assert choice.reference == int(np.argmin(pairwise.sum(axis=1)))
    assert np.allclose(choice.similarity, pairwise.sum(axis=1), rtol=1e-6)

    ref = choice.reference
    al = rlfd.align_pose(demos, ref)
    for d, aligned, path in zip(demos, al.aligned, al.paths):
        assert aligned.shape == demos[ref].shape
        assert np.array_equal(aligned[:, 0], demos[ref][:, 0])  # the reference's clock
        # Column i is the mean of the samples matched with reference sample i (positions).
        for i in (0, len(aligned) // 2, len(aligned) - 1):
            matched = d[path[path[:, 0] == i, 1]]
            assert np.allclose(aligned[i, 1:4], matched[:, 1:4].mean(axis=0), rtol=1e-12, atol=1e-15)
        assert np.allclose(np.linalg.norm(aligned[:, 4:8], axis=1), 1.0)
        assert np.array_equal(rlfd.warp_to_reference(demos[ref], d, path, time_column=0, quaternion_column=4), aligned)

    eu = [np.ascontiguousarray(d[:, 1:4]) for d in demos]
    c = rlfd.select_reference(eu)
    pe = np.array([[numpy_dtw(euclidean_cost(a, b))[0] for b in eu] for a in eu])
    assert np.allclose(c.pairwise, pe, rtol=1e-12)
    assert c.used_symmetry
    a2 = rlfd.align(eu, c.reference)
    assert a2.costs[c.reference] == 0.0


def test_dtw_bad_input_is_a_value_error():
    a = np.zeros((5, 2))
    with pytest.raises(ValueError, match="dtw: query must have 2 columns"):
        rlfd.dtw(a, np.zeros((5, 3)))
    with pytest.raises(ValueError, match="dtw: weights"):
        rlfd.dtw(a, a, weights=[1.0, -1.0])
    with pytest.raises(ValueError, match="dtw: band"):
        rlfd.dtw(a, a, band=-2)
    with pytest.raises(ValueError, match="band"):
        rlfd.dtw(a, np.zeros((12, 2)), band=2, widen_band=False)
    with pytest.raises(ValueError, match="dtw_pose: reference must have 8 columns"):
        rlfd.dtw_pose(a, a)
    p = pose_demo(10, 1.0, 0)
    with pytest.raises(ValueError, match="alpha"):
        rlfd.dtw_pose(p, p, alpha=np.ones(3))
    zero_q = p.copy()
    zero_q[3, 4:8] = 0.0
    with pytest.raises(ValueError, match="quaternion"):
        rlfd.learn_dtw_weights([p, zero_q])
    with pytest.raises(ValueError, match="demos"):
        rlfd.learn_dtw_weights(p)
    with pytest.raises(ValueError, match="reference"):
        rlfd.align_pose([p, p], 2)
    with pytest.raises(ValueError, match=r"demos\[1\] has a NaN"):
        rlfd.select_reference([a, np.full((3, 2), np.nan)])
