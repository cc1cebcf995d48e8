"""plugins/noise.py: a generator's PCG64 stream drawn by compiled fillers gives numpy's own numbers, so
the sensors' and motors' noise is what it was when numpy drew it."""

import numpy as np
import pytest

from plugins.noise import NOR_R, Draws


@pytest.mark.parametrize("seed", [0, 1, 12345])
def test_the_normals_are_numpys_standard_normals_in_any_split(seed):
    numpy, ours = np.random.default_rng(seed), Draws(np.random.default_rng(seed))
    for n in (1, 7, 1000, 2_000_000):  # the stream goes on from call to call
        drawn = ours.normal((n,))
        np.testing.assert_array_equal(drawn, numpy.standard_normal(n))
    # 2M draws reach the ziggurat's rare cases: the wedges and the base layer's tail beyond NOR_R
    # (P(|z| > 3.654) = 2.6e-4, about 500 of 2M)
    assert (np.abs(drawn) > NOR_R).sum() > 100


def test_uniforms_and_units_are_numpys_and_share_the_stream_with_the_normals():
    numpy, ours = np.random.default_rng(7), Draws(np.random.default_rng(7))
    np.testing.assert_array_equal(ours.uniform(-0.05, 0.05, (400, 2)), numpy.uniform(-0.05, 0.05, (400, 2)))
    np.testing.assert_array_equal(ours.unit((3, 500)), numpy.random((3, 500)))
    np.testing.assert_array_equal(ours.normal((4, 8)), numpy.standard_normal((4, 8)))


def test_the_generator_itself_does_not_advance_and_other_bit_generators_are_refused():
    generator = np.random.default_rng(3)
    before = generator.bit_generator.state
    Draws(generator).normal((100,))
    assert generator.bit_generator.state == before
    with pytest.raises(TypeError, match="PCG64"):
        Draws(np.random.Generator(np.random.Philox(0)))
