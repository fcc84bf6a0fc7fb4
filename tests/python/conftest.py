"""Shared fixtures of the Python bindings' tests: the `rlfd` tool and the C++ test helper (the C++ side of the
bit-for-bit comparisons), CSV writing in shortest exact form, and optional modules that CI requires."""

import importlib
import os
import subprocess

import numpy as np
import pytest

REQUIRED = os.environ.get("RLFD_REQUIRE_PYTHON") == "1"


def optional_module(name, why):
    """Imports `name`, or skips the test (fails it where RLFD_REQUIRE_PYTHON=1)."""
    try:
        return importlib.import_module(name)
    except ImportError as e:
        if REQUIRED:
            pytest.fail("RLFD_REQUIRE_PYTHON=1 but %s cannot be imported (%s): %s" % (name, why, e))
        pytest.skip("%s is not installed (%s): %s" % (name, why, e))


def _program(variable, what):
    path = os.environ.get(variable, "")
    if not path or not os.path.exists(path):
        if REQUIRED and variable == "RLFD_PYTHON_HELPER":
            pytest.fail("RLFD_REQUIRE_PYTHON=1 but %s (%s) is missing" % (what, variable))
        pytest.skip("%s is not built (%s; the examples are built with RLFD_BUILD_EXAMPLES=ON)" % (what, variable))
    return path


@pytest.fixture
def cli():
    """Runs the `rlfd` tool: cli(args...) -> dict of its summary lines (name -> list of tokens)."""
    exe = _program("RLFD_CLI", "the rlfd tool")

    def run(*args, check=True):
        p = subprocess.run([exe] + [str(a) for a in args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           universal_newlines=True)
        if check and p.returncode != 0:
            raise AssertionError("rlfd %s exited with %d: %s" % (" ".join(map(str, args)), p.returncode, p.stderr))
        out = {}
        for line in p.stdout.splitlines():
            parts = line.split()
            if parts:
                out[parts[0]] = parts[1:]
        return out

    return run


@pytest.fixture
def helper():
    """Runs the C++ test helper (tests/python/helper.cpp): helper(args...) -> rows of floats."""
    exe = _program("RLFD_PYTHON_HELPER", "the C++ test helper")

    def run(*args):
        p = subprocess.run([exe] + [str(a) for a in args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           universal_newlines=True, check=True)
        return [[float(v) for v in line.split()] for line in p.stdout.splitlines()]

    return run


def write_csv(path, columns, rows):
    """A CSV the library reads, every number in shortest exact form (repr)."""
    with open(path, "w") as f:
        f.write(",".join(columns) + "\n")
        for row in np.atleast_2d(rows):
            f.write(",".join(repr(float(v)) for v in row) + "\n")


def read_csv(path):
    """A numeric CSV with a header line: (columns, (n, m) array), exact."""
    with open(path) as f:
        lines = [line for line in f.read().splitlines() if line and not line.startswith("#")]
    columns = lines[0].split(",")
    return columns, np.array([[float(v) for v in line.split(",")] for line in lines[1:]])


def floats(tokens):
    return np.array([float(v) for v in tokens])


@pytest.fixture
def peer_data():
    """The peer reference data folder (pbdlib, KDL), or a skip."""
    d = os.environ.get("RLFD_PEER_DATA_DIR", "")
    if not d or not os.path.isdir(d):
        pytest.skip("no peer reference data (RLFD_PEER_DATA_DIR)")
    return d


def assert_rounding_close(actual, expected, ulps=8):
    """Equal up to rounding: |actual - expected| <= ulps * eps * max|expected|. For values the module and a C++
    program compute with the same library code where the compiler fused multiply-adds differently in the two
    translation units (-ffp-contract=fast, GCC's default for GNU C++), which moves the last bits."""
    actual, expected = np.asarray(actual), np.asarray(expected)
    assert actual.shape == expected.shape
    bound = ulps * np.finfo(float).eps * np.max(np.abs(expected))
    assert np.max(np.abs(actual - expected)) <= bound, (actual, expected)
