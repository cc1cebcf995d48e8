"""Low-variance resampling and KLD sizes; and what we found in filterpy 2.0.0's resamplers, which is why
plugins/localizers/resampling.py has its own."""

import numpy as np
import pytest
from filterpy.monte_carlo import resampling as filterpy_resampling

from plugins.localizers import kernels
from plugins.localizers.resampling import (
    effective_size,
    kld_count,
    kld_size,
    low_variance,
)


def float32_weights_short_of_one() -> np.ndarray:
    """2000 normalised float32 weights whose cumulative sum ends 4.8e-7 below 1 (seed 0, checked)."""
    x = np.random.default_rng(0).random(2000).astype(np.float32)
    weights = x / x.sum()
    assert np.cumsum(weights)[-1] < 1.0
    return weights


def test_low_variance_gives_each_particle_its_share_within_one_copy():
    weights = np.random.default_rng(1).random(500)
    weights /= weights.sum()
    for u in (0.0, 0.3, 0.999999):
        copies = np.bincount(low_variance(weights, u), minlength=len(weights))
        assert copies.sum() == 500
        assert np.all(np.abs(copies - 500 * weights) < 1.0 + 1e-9)  # systematic sampling's guarantee


def test_low_variance_compiled_and_numpy_agree_and_survive_float32_weights():
    weights = float32_weights_short_of_one()
    for u in (0.0, 0.5, 0.99999):
        index = low_variance(weights, u)
        assert index.max() == len(weights) - 1 if u > 0.999 else index.max() < len(weights)
        np.testing.assert_array_equal(index, kernels.low_variance(weights.astype(np.float64), u, len(weights)))
    np.testing.assert_array_equal(
        low_variance(weights, 0.2, 37), kernels.low_variance(weights.astype(np.float64), 0.2, 37)
    )


@pytest.mark.parametrize("name", ["systematic_resample", "stratified_resample"])
def test_filterpy_systematic_and_stratified_index_past_the_end_with_float32_weights(monkeypatch, name):
    """The last pointer ``(u + N - 1) / N`` lies beyond a cumulative sum that ends below 1: IndexError.
    ``u`` is fixed through filterpy's module-level ``random`` (numpy's global one, see below)."""
    monkeypatch.setattr(filterpy_resampling, "random", lambda *size: np.full(size, 0.99999) if size else 0.99999)
    with pytest.raises(IndexError):
        getattr(filterpy_resampling, name)(float32_weights_short_of_one())


def test_filterpy_residual_resample_is_biased(monkeypatch):
    """Its residual is ``weights - floor(N * weights)`` instead of ``N * weights - floor(...)``: for
    weights (0.3, 0.3, 0.3, 0.1) particle 3 should get 0.4 copies on average, it gets none."""
    rng = np.random.default_rng(0)
    monkeypatch.setattr(filterpy_resampling, "random", lambda n: rng.random(n))
    weights = np.array([0.3, 0.3, 0.3, 0.1])
    copies = np.mean(
        [np.bincount(filterpy_resampling.residual_resample(weights), minlength=4) for _ in range(400)], axis=0
    )
    assert copies[3] == 0.0  # unbiased: 0.4 (standard error over 400 draws ~0.025)
    ours = np.mean([np.bincount(low_variance(weights, u), minlength=4) for u in rng.random(400)], axis=0)
    np.testing.assert_allclose(ours, 4 * weights, atol=0.06)  # ~2 standard errors of 400 draws


def test_filterpy_resamplers_draw_from_numpys_global_state():
    assert filterpy_resampling.random is np.random.random  # unseedable by a run's Generator


def test_kld_size_grows_with_the_bins_and_tightens_with_epsilon():
    sizes = kld_size(np.array([1, 2, 10, 100, 1000]), epsilon=0.05, delta=0.01)
    assert sizes[0] == 1.0 and np.all(np.diff(sizes) > 0)
    # Fox 2003: ~k / (2 epsilon) * (1 + O(1/sqrt(k)))^3 bins; for k = 100, z = 2.326: 1355 particles
    assert sizes[3] == pytest.approx(99 / 0.1 * (1 - 2 / 891 + np.sqrt(2 / 891) * 2.3263) ** 3, rel=1e-4)
    assert kld_size(np.array([100]), 0.02, 0.01)[0] > sizes[3]


def test_kld_count_keeps_few_of_a_tight_cloud_and_many_of_a_wide_one():
    rng = np.random.default_rng(2)
    bins = np.array([0.02, 0.02, 0.1])
    tight = np.column_stack([rng.normal(0.5, 0.003, 5000), rng.normal(0.5, 0.003, 5000), rng.normal(0, 0.01, 5000)])
    wide = np.column_stack([rng.uniform(0, 1, 5000), rng.uniform(0, 1, 5000), rng.uniform(-np.pi, np.pi, 5000)])
    # the tight cloud straddles bin edges (0.5 m, 0 rad): 8 bins, whose bound is ~180 particles
    assert 100 <= kld_count(tight, bins, 0.05, 0.01, minimum=100) < 300
    assert kld_count(tight, bins, 0.05, 0.01, minimum=1000) == 1000
    assert kld_count(wide, bins, 0.05, 0.01, minimum=100) == 5000  # ~157000 bins: never enough samples


def test_effective_size():
    assert effective_size(np.full(10, 0.1)) == pytest.approx(10)
    assert effective_size(np.array([1.0, 0, 0])) == pytest.approx(1)
