#!/usr/bin/env python3
"""Runs one pytest file of the Python bindings' tests with this interpreter (CTest's python/<name> tests).

    run_pytest.py TEST_FILE

Without pytest, NumPy or the built module it prints RLFD_PYTHON_SKIPPED and exits 0 (CTest reports the test
as skipped), unless RLFD_REQUIRE_PYTHON=1 (CI), where it fails. A file that runs no test fails.
"""

import os
import sys


def main():
    if len(sys.argv) != 2:
        sys.stderr.write("usage: run_pytest.py TEST_FILE\n")
        return 2
    required = os.environ.get("RLFD_REQUIRE_PYTHON") == "1"
    missing = []
    for module in ("pytest", "numpy"):
        try:
            __import__(module)
        except ImportError as e:
            missing.append("%s (%s)" % (module, e))
    if not missing:
        try:
            import rlfd  # noqa: F401
        except ImportError as e:
            missing.append("the rlfd module from PYTHONPATH=%s (%s)" % (os.environ.get("PYTHONPATH", ""), e))
    if missing:
        if required:
            sys.stderr.write("FAILED: RLFD_REQUIRE_PYTHON=1 but %s cannot import %s\n" % (sys.executable, ", ".join(missing)))
            return 1
        print("RLFD_PYTHON_SKIPPED: %s cannot import %s; on Debian: apt-get install python3-pytest python3-numpy "
              "pybind11-dev python3-dev (scripts/deps)" % (sys.executable, ", ".join(missing)))
        return 0
    import pytest
    code = pytest.main([sys.argv[1], "-q", "-rs", "-p", "no:cacheprovider"])
    if code == pytest.ExitCode.NO_TESTS_COLLECTED:
        sys.stderr.write("FAILED: %s collected no test\n" % sys.argv[1])
        return 1
    return int(code)


if __name__ == "__main__":
    sys.exit(main())
