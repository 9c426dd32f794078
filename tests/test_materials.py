"""netheat.materials: Solid.to_dict / Solid.from_dict round trips, k(T) as data (PolynomialK), and the solid
that a LAMMPS stage records in a packing's metadata."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

import netheat as nh
from netheat.materials import GLASS, LI4SIO4, STEEL304, PolynomialK, Solid

#: Temperatures [K] at which k(T) must come back bit for bit: near room temperature, 500 C, 800 C.
TEMPERATURES = (300.0, 773.15, 1073.15)

CUSTOM = Solid.parse("k=1.7,E=70e9,nu=0.22,M=0.1,rho=3100,cp=750")


def _json_round_trip(solid: Solid) -> Solid:
    return Solid.from_dict(json.loads(json.dumps(solid.to_dict())))


def _assert_same_solid(a: Solid, b: Solid):
    for f in dataclasses.fields(Solid):
        va, vb = getattr(a, f.name), getattr(b, f.name)
        assert va == vb and type(va) is type(vb), f.name
    for T in TEMPERATURES:
        assert a.at(T).k == b.at(T).k, T


@pytest.mark.parametrize("solid", [GLASS, STEEL304, LI4SIO4, CUSTOM], ids=lambda s: s.name)
def test_every_field_survives_json(solid):
    back = _json_round_trip(solid)
    assert back == solid
    _assert_same_solid(back, solid)


def test_li4sio4_keeps_its_k_of_T_through_json():
    back = _json_round_trip(LI4SIO4)
    assert isinstance(back.k_of_T, PolynomialK)
    k = [back.at(T).k for T in TEMPERATURES]
    assert k == [LI4SIO4.at(T).k for T in TEMPERATURES]
    assert k[1] == pytest.approx(2.19, abs=5e-3)  # RN code: 2.19 W/m/K at 500 C
    assert len(set(k)) == 3  # really temperature dependent, not the 20 C constant
    assert back.at(293.15).k == LI4SIO4.k


def test_li4sio4_polynomial_is_the_rn_code_formula():
    """Highest power first in t = T - 273.15 [C], summed in the printed order (the former function, bit for bit)."""
    T = np.linspace(250.0, 1300.0, 2001)
    t = T - 273.15
    formula = 7.317e-12 * t ** 4 - 1.302e-8 * t ** 3 + 8.712e-6 * t ** 2 - 0.002876 * t + 2.620
    assert np.array_equal(LI4SIO4.k_of_T(T), formula)
    assert PolynomialK((2.0, 1.0))(283.15) == pytest.approx(21.0)  # 2 t + 1 at t = 10 C


def test_a_python_function_k_of_T_is_recorded_as_not_stored_and_refused():
    solid = Solid(k=2.0, E=80e9, nu=0.25, molar_mass=0.1, name="mine", k_of_T=lambda T: 2.0 + 1e-3 * (T - 300.0))
    d = json.loads(json.dumps(solid.to_dict()))
    assert d["k_of_T"]["kind"] == "callable" and d["k_of_T"]["stored"] is False
    assert "lambda" in d["k_of_T"]["name"]
    with pytest.raises(nh.InputError) as e:
        Solid.from_dict(d)
    assert e.value.field == "k_of_T"
    msg = str(e.value)
    assert "k_of_T" in msg and "solid=" in msg and "--solid" in msg and "mine" in msg


def test_from_dict_reads_the_older_five_field_record():
    old = {"name": "glass", "k": 1.2, "E": 63e9, "nu": 0.2, "molar_mass": 60.08e-3, "density": 2500.0}
    s = Solid.from_dict(old)
    assert (s.k, s.E, s.nu, s.molar_mass, s.density, s.name) == (1.2, 63e9, 0.2, 60.08e-3, 2500.0, "glass")
    assert s.k_of_T is None


@pytest.mark.parametrize("d,field", [
    ({"k": 1.2, "E": 63e9, "nu": 0.2}, "solid"),                              # molar_mass missing
    ({"k": 1.2, "E": 63e9, "nu": 0.2, "molar_mass": 0.06, "kk": 1}, "solid"),  # unknown field
    ({"k": 1.2, "E": 63e9, "nu": 0.2, "molar_mass": 0.06, "k_of_T": {"kind": "spline"}}, "k_of_T"),
    ({"k": -1.2, "E": 63e9, "nu": 0.2, "molar_mass": 0.06}, "k"),
    ({"k": "1.2", "E": 63e9, "nu": 0.2, "molar_mass": 0.06}, "k"),
])
def test_from_dict_names_the_bad_field(d, field):
    with pytest.raises(nh.InputError) as e:
        Solid.from_dict(d)
    assert e.value.field == field


# ------------------------------------------------------------------------------ the LAMMPS protocols' record
def test_lammps_stage_metadata_keeps_k_of_T(tmp_path):
    """What pour/vibrate/compress write (``_stiffness_meta``) and read back (``_solid_of``) through a packing file.

    The former 5-field record dropped k(T): a packing poured with Li4SiO4 came back with k = 2.566 W/m/K (20 C)
    at every temperature."""
    from netheat.lammps import model as P

    model = P.GrainModel.for_solid(LI4SIO4)
    meta = P._stiffness_meta(LI4SIO4, model, 1e-6, 1e-3, 0.2)
    pk = nh.gallery.simple_cubic((2, 2, 2), radius=1e-3)
    pk = nh.Packing(pk.positions, pk.radii, box=pk.box, metadata={**pk.metadata, **meta})
    path = nh.write_packing(pk, tmp_path / "li.dump")
    back = nh.read_packing(path)
    solid = P._solid_of(back, None)
    assert solid.at(773.15).k == LI4SIO4.at(773.15).k
    assert solid == LI4SIO4
    _assert_same_solid(solid, LI4SIO4)
    assert P._solid_dict(solid) == P._solid_dict(LI4SIO4) == back.metadata["solid"]


def test_lammps_stage_refuses_a_lost_k_of_T_and_takes_an_explicit_solid(tmp_path):
    from netheat.lammps import model as P

    mine = Solid(k=2.0, E=80e9, nu=0.25, molar_mass=0.1, name="mine", k_of_T=lambda T: 2.0 + 1e-3 * (T - 300.0))
    pk = nh.gallery.simple_cubic((2, 2, 2), radius=1e-3)
    pk = nh.Packing(pk.positions, pk.radii, box=pk.box, metadata={"solid": P._solid_dict(mine)})
    back = nh.read_packing(nh.write_packing(pk, tmp_path / "mine.dump"))
    with pytest.raises(nh.InputError) as e:
        P._solid_of(back, None)
    assert e.value.field == "k_of_T" and "--solid" in str(e.value) and "mine.dump" in str(e.value)
    assert P._solid_of(back, mine) is mine
