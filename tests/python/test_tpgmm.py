"""TP-GMM, GMR and TP-GMR: fit_tpgmm and its BIC sweep against `rlfd tpgmm-fit`, TpGmr against `rlfd reproduce`
(the same library calls) and against a NumPy product of Gaussians (Eq. 4) followed by a NumPy GMR, Gmr against
the C++ helper, its derivative against central differences, vectorised against single predictions, bad input."""

import numpy as np
import pytest

import rlfd
from conftest import assert_rounding_close, read_csv, write_csv


def rotation(theta):
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


def affine_frame(theta, origin):
    a = np.eye(3)
    a[1:, 1:] = rotation(theta)
    return rlfd.TaskFrame(a, np.array([0.0, *origin]))


def demos_and_frames(count=5, n=60, seed=0):
    """2-D reaching motions (t, x, y) from a start frame to a goal frame, each placed at random."""
    rng = np.random.default_rng(seed)
    demos, frames = [], []
    for _ in range(count):
        start, goal = rng.uniform(-1, 1, 2), rng.uniform(2, 3, 2)
        f = [affine_frame(rng.uniform(-0.5, 0.5), start), affine_frame(rng.uniform(-0.5, 0.5), goal)]
        t = np.linspace(0, 1, n)
        s = 3 * t ** 2 - 2 * t ** 3
        path = start[None, :] * (1 - s[:, None]) + goal[None, :] * s[:, None]
        path += 0.3 * np.sin(np.pi * t)[:, None] * np.array([0.0, 1.0]) + rng.normal(0, 0.005, (n, 2))
        demos.append(np.column_stack([t, path]))
        frames.append(f)
    return demos, frames


def write_inputs(tmp_path, demos, frames):
    files = []
    for k, d in enumerate(demos):
        files.append(tmp_path / ("demo_%d.csv" % (k + 1)))
        write_csv(files[-1], ["t", "x", "y"], d)
    cols = ["demo", "frame"] + ["A%d%d" % (i, j) for i in range(1, 4) for j in range(1, 4)] + ["b1", "b2", "b3"]
    rows = [[m + 1, p + 1, *f.A.reshape(-1), *f.b] for m, fs in enumerate(frames) for p, f in enumerate(fs)]
    write_csv(tmp_path / "frames.csv", cols, rows)
    return files, tmp_path / "frames.csv"


def numpy_tp_gmr(model, frames, times):
    """Eq. (4) then GMR from dimension 0, in NumPy."""
    k = model.n_components
    mus, sigmas = [], []
    for i in range(k):
        lam, eta = 0, 0
        for p, f in enumerate(frames):
            s = f.A @ model.covariances[i, p] @ f.A.T
            li = np.linalg.inv(s)
            lam = lam + li
            eta = eta + li @ (f.A @ model.means[i, p] + f.b)
        sig = np.linalg.inv(lam)
        mus.append(sig @ eta)
        sigmas.append(sig)
    means, covs = [], []
    for t in times:
        logw = np.array([np.log(model.priors[i]) - 0.5 * np.log(2 * np.pi * sigmas[i][0, 0])
                         - 0.5 * (t - mus[i][0]) ** 2 / sigmas[i][0, 0] for i in range(k)])
        h = np.exp(logw - logw.max())
        h /= h.sum()
        mi = [mus[i][1:] + sigmas[i][1:, 0] / sigmas[i][0, 0] * (t - mus[i][0]) for i in range(k)]
        ci = [sigmas[i][1:, 1:] - np.outer(sigmas[i][1:, 0], sigmas[i][0, 1:]) / sigmas[i][0, 0] for i in range(k)]
        m = sum(h[i] * mi[i] for i in range(k))
        means.append(m)
        covs.append(sum(h[i] * (ci[i] + np.outer(mi[i], mi[i])) for i in range(k)) - np.outer(m, m))
    return np.array(means), np.array(covs)


def test_fit_tpgmm_and_the_bic_sweep_match_the_cli(cli, tmp_path):
    demos, frames = demos_and_frames()
    files, frames_csv = write_inputs(tmp_path, demos, frames)
    data = rlfd.frame_data(demos, frames)
    assert len(data) == 2 and data[0].shape == (300, 3)
    assert np.allclose(frames[0][1].to_world(data[1][:60]), demos[0], atol=1e-12)

    out = cli("tpgmm-fit", *files, "--frames", frames_csv, "--components", 4, "--seed", 3, "--out", tmp_path / "k4.model")
    fit = rlfd.fit_tpgmm(data, 4, seed=3)
    assert fit.log_likelihood == float(out["log_likelihood"][0])
    assert fit.iterations == int(out["iterations"][0]) and fit.status == out["status"][0]
    loaded = rlfd.load_model(str(tmp_path / "k4.model"))
    assert isinstance(loaded, rlfd.TaskParameterizedGmm)
    assert np.array_equal(loaded.means, fit.model.means) and np.array_equal(loaded.covariances, fit.model.covariances)

    out = cli("tpgmm-fit", *files, "--frames", frames_csv, "--components", "auto:2-5", "--init", "time",
              "--out", tmp_path / "best.model")
    sel = rlfd.select_tpgmm_components(data, 2, 5, init="time_bins")
    for k, b in zip(sel.n_components, sel.bic):
        assert b == float(out["bic_%d" % k][0])
    assert sel.best_n_components == int(out["components"][0])
    assert sel.n_parameters[0] == rlfd.mixture_num_parameters(2, 3, 2)


def test_tp_gmr_matches_the_cli_and_a_numpy_product(cli, tmp_path):
    demos, frames = demos_and_frames()
    files, frames_csv = write_inputs(tmp_path, demos, frames)
    cli("tpgmm-fit", *files, "--frames", frames_csv, "--components", 4, "--out", tmp_path / "m.model")
    model = rlfd.load_model(str(tmp_path / "m.model"))
    new = [affine_frame(0.3, [0.5, -0.5]), affine_frame(-0.2, [2.5, 2.2])]
    (tmp_path / "new").mkdir()
    _, new_csv = write_inputs(tmp_path / "new", demos[:1], [new])
    times = np.linspace(0, 1, 41)
    write_csv(tmp_path / "times.csv", ["t"], times[:, None])
    cli("reproduce", tmp_path / "m.model", "--frames", new_csv, "--times", tmp_path / "times.csv", "--full-cov",
        "--out", tmp_path / "traj.csv")
    rows = read_csv(tmp_path / "traj.csv")[1]
    gmr = rlfd.TpGmr(model, [0], [1, 2], new)
    mean, cov = gmr.predict(times)
    assert mean.shape == (41, 2) and cov.shape == (41, 2, 2)
    assert_rounding_close(mean, rows[:, 1:3])
    assert_rounding_close(cov.reshape(41, 4), rows[:, 3:7])
    m_np, c_np = numpy_tp_gmr(model, new, times)
    assert np.allclose(mean, m_np, rtol=1e-9, atol=1e-12)
    assert np.allclose(cov, c_np, rtol=1e-7, atol=1e-14)
    # The product mixture, and TpGmr = Gmr on it.
    prod = model.product(new)
    g = rlfd.Gmr(prod, [0], [1, 2])
    m2, c2 = g.predict(times)
    assert_rounding_close(m2, mean)
    assert gmr.set_frames(frames[0]) == "ok"
    assert not np.allclose(gmr.predict(0.5)[0], mean[20])


def test_gmr_matches_the_library_and_its_derivative(helper, tmp_path):
    t = np.linspace(0, 2, 400)
    x = np.column_stack([t, np.sin(3 * t), t ** 2 + 0.1 * np.cos(7 * t)])
    fit = rlfd.fit_gmm(x, 5, init="time_bins")
    path = str(tmp_path / "g.model")
    rlfd.save_model(path, fit.model)
    gmr = rlfd.Gmr(fit.model, [0], [1, 2])
    for ti in (0.0, 0.37, 1.5):
        mean, cov, jac = gmr.predict(ti, derivative=True)
        rows = helper("gmr", path, repr(ti))
        assert_rounding_close(mean, rows[0])
        assert_rounding_close(cov.reshape(-1), rows[1])
        assert_rounding_close(jac.reshape(-1), rows[2])
        h = 1e-6
        d = (gmr.predict(ti + h)[0] - gmr.predict(ti - h)[0]) / (2 * h)
        assert np.allclose(jac[:, 0], d, rtol=1e-6, atol=1e-8)
    many_mean, many_cov, many_jac, status = gmr.predict(np.ascontiguousarray(t[::50]), derivative=True, return_status=True)
    assert status == ["ok"] * 8
    for k, ti in enumerate(t[::50]):
        one = gmr.predict(float(ti), derivative=True)
        assert np.array_equal(many_mean[k], one[0]) and np.array_equal(many_cov[k], one[1])
        assert np.array_equal(many_jac[k], one[2])
    two_in = rlfd.Gmr(fit.model, [0, 1], [2])
    m, c = two_in.predict([0.5, 0.2])
    assert m.shape == (1,) and c.shape == (1, 1)
    assert two_in.predict(np.array([[0.5, 0.2], [0.6, 0.1]]))[0].shape == (2, 1)


def test_tpgmm_bad_input_is_a_value_error():
    demos, frames = demos_and_frames(2, 20)
    data = rlfd.frame_data(demos, frames)
    with pytest.raises(ValueError, match=r"fit_tpgmm: frame_data\[1\] has shape"):
        rlfd.fit_tpgmm([data[0], data[1][:10]], 2)
    with pytest.raises(ValueError, match="fit_tpgmm: frame_data must be a list"):
        rlfd.fit_tpgmm(data[0], 2)
    with pytest.raises(ValueError, match="frames"):
        rlfd.frame_data(demos, frames[:1])
    with pytest.raises(ValueError, match="TaskFrame"):
        rlfd.TaskFrame(np.zeros((3, 3)), np.zeros(3))
    model = rlfd.fit_tpgmm(data, 2).model
    with pytest.raises(ValueError, match="TpGmr: input_dims"):
        rlfd.TpGmr(model, [3], [1, 2])
    gmr = rlfd.TpGmr(model, [0], [1, 2])
    with pytest.raises(ValueError, match="TpGmr.set_frames: frames has 1 frames"):
        gmr.set_frames(frames[0][:1])
    with pytest.raises(ValueError, match="TpGmr.predict: x has a NaN"):
        gmr.predict([0.1, np.nan])
    with pytest.raises(ValueError, match="TpGmr.predict: x must be one input"):
        gmr.predict(np.zeros((3, 2)))
