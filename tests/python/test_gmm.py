"""fit_gmm, select_gmm_components and the model files: against the `rlfd` tool (the same code path, bit for
bit), against scikit-learn's GaussianMixture from the same start, and on bad input; EM releases the GIL."""

import threading
import time

import numpy as np
import pytest

import rlfd
from conftest import floats, optional_module, write_csv


def blobs(n=600, seed=0):
    rng = np.random.default_rng(seed)
    centres = np.array([[0.0, 0.0, 0.0], [4.0, 1.0, -1.0], [1.0, 5.0, 2.0]])
    x = np.vstack([rng.normal(c, [1.0, 0.6, 0.8], size=(n // 3, 3)) for c in centres])
    return x[rng.permutation(len(x))]


def test_fit_gmm_matches_the_cli_bit_for_bit(cli, tmp_path):
    x = blobs()
    data = tmp_path / "data.csv"
    write_csv(data, ["a", "b", "c"], x)
    model = tmp_path / "fit.model"
    out = cli("gmm-fit", data, "--components", 3, "--seed", 7, "--reg", 1e-5, "--init-reg", 1e-5, "--tol", 1e-6,
              "--out", model)
    fit = rlfd.fit_gmm(x, 3, seed=7, regularization=1e-5, init_regularization=1e-5, tolerance=1e-6)
    assert fit.status == out["status"][0]
    assert fit.iterations == int(out["iterations"][0])
    assert fit.log_likelihood == float(out["log_likelihood"][0])
    assert fit.avg_log_likelihood == float(out["avg_log_likelihood"][0])
    loaded = rlfd.load_model(str(model))
    assert np.array_equal(loaded.priors, fit.model.priors)
    assert np.array_equal(loaded.means, fit.model.means)
    assert np.array_equal(loaded.covariances, fit.model.covariances)


def test_time_bin_initialisation_matches_the_cli(cli, tmp_path):
    t = np.linspace(0, 1, 300)
    x = np.column_stack([t, np.sin(6 * t), np.cos(4 * t)])
    data = tmp_path / "data.csv"
    write_csv(data, ["t", "x", "y"], x)
    out = cli("gmm-fit", data, "--components", 4, "--init", "time", "--reg", 1e-6, "--init-reg", 1e-6)
    fit = rlfd.fit_gmm(x, 4, init="time_bins", time_column=0)
    assert fit.log_likelihood == float(out["log_likelihood"][0])
    assert fit.iterations == int(out["iterations"][0])


def test_bic_sweep_matches_the_cli(cli, tmp_path):
    x = blobs(300, seed=3)
    data = tmp_path / "data.csv"
    write_csv(data, ["a", "b", "c"], x)
    model = tmp_path / "best.model"
    out = cli("gmm-fit", data, "--components", "auto:1-5", "--seed", 2, "--reg", 1e-6, "--init-reg", 1e-6,
              "--out", model)
    sel = rlfd.select_gmm_components(x, 1, 5, seed=2)
    assert list(sel.n_components) == [1, 2, 3, 4, 5]
    for k, b in zip(sel.n_components, sel.bic):
        assert b == float(out["bic_%d" % k][0])
    assert sel.best_n_components == int(out["components"][0]) == 3
    assert sel.bic[sel.best_index] == min(sel.bic)
    n_params = rlfd.mixture_num_parameters(3, 3)
    assert n_params == 2 + 3 * (3 + 6)
    assert sel.bic[2] == pytest.approx(-2 * sel.log_likelihood[2] + n_params * np.log(len(x)), rel=1e-15)
    assert np.array_equal(rlfd.load_model(str(model)).means, sel.best.model.means)


def test_fit_gmm_matches_scikit_learn_from_the_same_start():
    mixture = optional_module("sklearn.mixture", "the scikit-learn oracle of fit_gmm")
    x = blobs(900, seed=5)
    rng = np.random.default_rng(1)
    k, d = 3, x.shape[1]
    means = x[rng.choice(len(x), k, replace=False)]
    covs = np.array([np.cov(x.T) for _ in range(k)])
    priors = np.full(k, 1.0 / k)
    start = rlfd.GaussianMixture(priors, means, covs)
    iterations = 25
    fit = rlfd.fit_gmm(x, init=start, regularization=1e-6, tolerance=0.0, min_iterations=iterations,
                       max_iterations=iterations)
    assert fit.iterations == iterations
    import warnings
    from sklearn.exceptions import ConvergenceWarning
    sk = mixture.GaussianMixture(n_components=k, covariance_type="full", reg_covar=1e-6, max_iter=iterations, tol=0.0,
                                 weights_init=priors, means_init=means, precisions_init=np.linalg.inv(covs),
                                 init_params="random")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        sk.fit(x)
    assert sk.n_iter_ == iterations
    assert fit.avg_log_likelihood == pytest.approx(sk.score(x), rel=1e-6)
    order = np.argsort(sk.means_[:, 0])
    assert np.allclose(np.sort(fit.model.means[:, 0]), sk.means_[order, 0], rtol=1e-6, atol=1e-8)
    assert fit.model.log_likelihood(x) == pytest.approx(fit.log_likelihood, rel=1e-12)
    assert d == 3


def test_model_files_round_trip_bit_for_bit(tmp_path):
    fit = rlfd.fit_gmm(blobs(), 3)
    path = str(tmp_path / "m.model")
    rlfd.save_model(path, fit.model, columns=["a", "b", "c"], input_range=[[-3.0, 7.0]], regularization=1e-6)
    model, settings = rlfd.load_model(path, return_settings=True)
    assert isinstance(model, rlfd.GaussianMixture)
    assert np.array_equal(model.covariances, fit.model.covariances)
    assert settings["columns"] == ["a", "b", "c"] and settings["input_range"] == [(-3.0, 7.0)]
    with pytest.raises(FileNotFoundError):
        rlfd.load_model(str(tmp_path / "missing.model"))
    bad = tmp_path / "bad.model"
    bad.write_text("rlfd-model 1\ntype gmm\ndim x\n")
    with pytest.raises(ValueError, match="bad.model:3"):
        rlfd.load_model(str(bad))


@pytest.mark.parametrize("make, match", [
    (lambda x: x.astype(np.float32), "float64"),
    (lambda x: x.astype(np.int64), "float64"),
    (lambda x: x[::2], "C-contiguous"),
    (lambda x: np.asfortranarray(x), "C-contiguous"),
    (lambda x: np.ascontiguousarray(x[:, 0]), "2-D"),
    (lambda x: x.reshape(1, *x.shape), "2-D"),
    (lambda x: np.where(np.arange(x.size).reshape(x.shape) == 7, np.nan, x), r"NaN at \[2, 1\]"),
    (lambda x: np.where(np.arange(x.size).reshape(x.shape) == 7, np.inf, x), "infinity"),
    (lambda x: "abc", "string"),
    (lambda x: None, "None"),
    (lambda x: [[1.0, "a"]], "not an array of numbers"),
])
def test_bad_data_is_a_value_error_naming_x(make, match):
    with pytest.raises(ValueError, match="fit_gmm: X .*" + match):
        rlfd.fit_gmm(make(blobs(60)), 2)


def test_bad_settings_are_value_errors_naming_them():
    x = blobs(60)
    for kwargs, name in [({"n_components": 0}, "n_components"), ({"n_components": 61}, "n_components"),
                         ({"n_components": 2, "init": "random"}, "init"), ({"n_components": 2, "seed": -1}, "seed"),
                         ({"n_components": 2, "regularization": -1.0}, "regularization"),
                         ({"n_components": 2, "tolerance": float("nan")}, "tolerance"),
                         ({"n_components": 2, "max_iterations": 0}, "max_iterations"),
                         ({"n_components": 2, "init": "time_bins", "time_column": 3}, "time_column")]:
        with pytest.raises(ValueError, match="fit_gmm: " + name):
            rlfd.fit_gmm(x, **kwargs)
    with pytest.raises(ValueError, match="k_max"):
        rlfd.select_gmm_components(x, 3, 2)
    with pytest.raises(ValueError, match="init"):
        rlfd.select_gmm_components(x, 1, 2, init=rlfd.fit_gmm(x, 2).model)
    with pytest.raises(ValueError, match="GaussianMixture: covariances"):
        rlfd.GaussianMixture([1.0], [[0.0, 0.0]], [[[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]])
    with pytest.raises(ValueError, match="not positive definite"):
        rlfd.GaussianMixture([1.0], [[0.0, 0.0]], [[[1.0, 2.0], [2.0, 1.0]]])
    with pytest.raises(ValueError, match="priors do not sum to one"):
        rlfd.GaussianMixture([0.3], [[0.0]], [[[1.0]]])


def test_the_fit_releases_the_gil():
    rng = np.random.default_rng(2)
    x = rng.normal(size=(40000, 8))
    span = {}

    def fit():
        span["start"] = time.perf_counter()
        span["fit"] = rlfd.fit_gmm(x, 10, tolerance=0.0, min_iterations=30, max_iterations=30)
        span["end"] = time.perf_counter()

    worker = threading.Thread(target=fit)
    ticks = []
    worker.start()
    while worker.is_alive():
        ticks.append(time.perf_counter())
        time.sleep(0)
    worker.join()
    assert span["fit"].iterations == 30
    # This thread ran Python while the fit was inside the C++ call: impossible with the GIL held.
    during = [t for t in ticks if span["start"] < t < span["end"]]
    assert len(during) > 10
