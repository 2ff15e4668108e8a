"""Suite-wide pytest configuration."""

import os

import pytest

MAX_AUTO_WORKERS = 8
"""Most workers ``-n auto`` starts.  The suite takes about 16 CPU-minutes and its slowest test
about 80 s, so more workers cannot bring it much under two minutes, while each one holds its
own MuJoCo models and starts its own processes.  ``PYTEST_XDIST_AUTO_NUM_WORKERS`` or
``-n N`` still choose any number."""


@pytest.hookimpl(hookwrapper=True, optionalhook=True)
def pytest_xdist_auto_num_workers(config):
    """``-n auto``: one worker per CPU, as pytest-xdist counts them, at most MAX_AUTO_WORKERS."""
    outcome = yield
    if "PYTEST_XDIST_AUTO_NUM_WORKERS" not in os.environ:
        outcome.force_result(min(outcome.get_result(), MAX_AUTO_WORKERS))
