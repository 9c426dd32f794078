import numpy as np
import pytest

import netheat as nh


def printed_digits_ok(value, printed: str) -> bool:
    """True if ``value`` rounds to ``printed`` (a number as printed in model.md): |value - printed| is at most
    half a unit in the last printed digit."""
    s = printed.strip().lower()
    mant, _, exp = s.partition("e")
    decimals = len(mant.split(".")[1]) if "." in mant else 0
    ulp = 10.0 ** (-decimals) * (10.0 ** int(exp) if exp else 1.0)
    return abs(float(value) - float(s)) <= 0.5 * ulp * (1 + 1e-9)


@pytest.fixture
def glass():
    return nh.materials.GLASS


@pytest.fixture
def helium_1atm_300():
    return nh.Gas.helium(1e5, 300.0)


@pytest.fixture(scope="session")
def random_bed():
    """A random dense bed (x, y periodic, walls on z) with contacts and gaps."""
    return nh.gallery.random_dense(600, radius=1.15e-3, phi=0.58, seed=3, periodic=(True, True, False))
