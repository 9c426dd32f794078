"""Force-similar compression: overlaps belong to the real modulus whatever the simulated one."""

import numpy as np
import pytest

import netheat as nh
from netheat.hertz import hertz_radius_scale
from netheat.lammps import compress, pour
from netheat.contact_units import find_units


@pytest.fixture(scope="module")
def bed():
    return pour(60, 2.3e-3, cylinder=4.5e-3, seed=7, modulus=6.3e8, progress=False).packing


def mean_overlap(pk):
    """The Hertz-force-weighted overlap <d^(3/2)>^(2/3) / r of the grain contacts: the sum of d^(3/2) carries
    the load (F ~ E* R^(1/2) d^(3/2)), so it is the statistic the similarity fixes; a median of ~100 contacts
    of a 60-grain bed swings with a handful of them."""
    u = find_units(pk)
    gg = (u.wall < 0) & u.contacting
    return float(np.mean((u.overlap[gg] / u.r_eff[gg]) ** 1.5) ** (2 / 3))


def test_similar_overlaps_do_not_depend_on_the_simulated_modulus(bed):
    P = 2e5
    soft = compress(bed, pressure=P, modulus=6.3e8, similarity=True, progress=False)
    stiff = compress(bed, pressure=P, modulus=6.3e9, similarity=True, progress=False)
    plain = compress(bed, pressure=P, modulus=6.3e8, similarity=False, progress=False)
    d_soft, d_stiff, d_plain = mean_overlap(soft.packing), mean_overlap(stiff.packing), mean_overlap(plain.packing)
    # Hertz: d ~ (F/E*)^(2/3); without similarity the 100x softer grain overlaps 100^(2/3) = 21.5x more.
    assert d_plain / d_soft == pytest.approx(100 ** (2 / 3), rel=0.5)
    assert d_soft / d_stiff == pytest.approx(1.0, rel=0.35)
    assert abs(soft.measured["stress_error"]) < 0.05  # in real units
    md = soft.packing.metadata
    assert md["E_contact"] == nh.materials.GLASS.E and md["force_scale"] == pytest.approx(1e-2, rel=1e-12)
    assert hertz_radius_scale(soft.packing, nh.materials.GLASS) == 1.0
    assert hertz_radius_scale(plain.packing, nh.materials.GLASS) == pytest.approx((6.3e8 / 63e9) ** (1 / 3), rel=1e-9)
