"""The user cache's location, and pointing a process at another one for a while."""

import os

import pytest

from tooltransfer_env.cache import CACHE_ENV, cache_at, cache_dir


@pytest.mark.parametrize("before", [None, "/some/user/cache"])
def test_cache_at_points_elsewhere_and_restores_even_after_an_error(monkeypatch, tmp_path, before):
    if before is None:
        monkeypatch.delenv(CACHE_ENV, raising=False)
    else:
        monkeypatch.setenv(CACHE_ENV, before)
    outside = cache_dir()
    with pytest.raises(RuntimeError), cache_at(tmp_path):
        assert cache_dir() == tmp_path
        raise RuntimeError("a run that fails inside")
    assert cache_dir() == outside
    assert (CACHE_ENV in os.environ) == (before is not None)
