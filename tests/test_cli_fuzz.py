"""Property-based fuzzing of ``netheat keff`` arguments: nonsense gets one line on stderr and exit 2.

The invariant, for any argument list: ``netheat.cli.main(argv)`` returns 0 (and with ``--json`` prints exactly
one JSON object, nothing else, on stdout) or returns 2 with exactly one non-empty line on stderr and no
traceback. Any other exception or exit status is a failure.

``NETHEAT_FUZZ_EXAMPLES`` sets the number of examples (default 200; a long run uses 10000). The run is
derandomized, so CI sees the same examples every time.
"""

import collections
import contextlib
import io
import json
import os

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import netheat as nh
from netheat.cli import main

EXAMPLES = int(os.environ.get("NETHEAT_FUZZ_EXAMPLES", "200"))
# validation/fuzz_readers.py: a random (not derandomized) long run that writes its tally of exit statuses here.
TALLY_PATH = os.environ.get("NETHEAT_FUZZ_TALLY")
TALLY = collections.Counter()
FUZZ = settings(max_examples=EXAMPLES, deadline=None, derandomize=not os.environ.get("NETHEAT_FUZZ_RANDOM"),
                database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.function_scoped_fixture])


@pytest.fixture(scope="module")
def packings(tmp_path_factory):
    """Tiny packing files: 12 grains between walls on every axis, and a fully periodic cell of 27."""
    d = tmp_path_factory.mktemp("fuzz")
    walled = nh.write_packing(nh.gallery.simple_cubic((2, 2, 3), 1e-3, gap=-1e-7), d / "walled.dump")
    cell = nh.write_packing(nh.gallery.simple_cubic((3, 3, 3), 1e-3, gap=-1e-7, periodic=(True,) * 3),
                            d / "cell.dump")
    return [str(walled), str(cell), str(d / "missing.dump"), str(d)]


def _reject_constant(name):
    raise ValueError(f"{name} is not JSON")


def run_cli(argv):
    """main(argv) in-process: (status, stdout, stderr). A SystemExit counts as a return with its code."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main(argv)
        except SystemExit as exc:  # main returns its status; tolerate a bare exit, but check its code
            rc = exc.code
    return rc, out.getvalue(), err.getvalue()


def check_invariant(argv):
    rc, out, err = run_cli(argv)
    if rc == 0:
        assert "Traceback" not in out + err
        if out.startswith("usage:"):  # --help (or an abbreviation of it) among the tokens
            return rc, out, err
        json_flag = "--json" in argv[:argv.index("--")] if "--" in argv else "--json" in argv
        if json_flag or out.lstrip().startswith("{"):
            obj = json.loads(out, parse_constant=_reject_constant)  # one object; NaN/Infinity are not JSON
            assert isinstance(obj, dict) and out.count("\n") == 1, out[:200]
        else:
            assert out.strip(), "success without output"
        return rc, out, err
    assert rc == 2, f"exit status {rc!r} for {argv}: {err[-2000:]}"
    assert out == "", f"an error with output on stdout for {argv}: {out[:200]!r}"
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].strip(), f"stderr is not one line for {argv}: {err!r}"
    assert "Traceback" not in err
    assert lines[0].startswith("netheat"), lines[0]
    return rc, out, err


# ------------------------------------------------------------------------------------------------ strategies
GARBAGE = st.text(alphabet=st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=12)
NUMBER_WORDS = ["0", "1", "-1", "0.5", "1e5", "101325", "293.15", "1e-12", "1e-300", "5e-324", "1e300", "1e308",
                "1e999", "-1e999", "nan", "NaN", "-nan", "inf", "-inf", "Infinity", "", " ", "1_000", "0x10", "1/2",
                "1,5", "e5", "--1", "+3", "  7  ", "1e", "١٢"]
NUMBERS = st.one_of(st.sampled_from(NUMBER_WORDS),
                    st.floats(allow_nan=True, allow_infinity=True).map(repr),
                    st.integers(-10 ** 30, 10 ** 30).map(str), GARBAGE)


def mostly(valid, anything=NUMBERS):
    """Seven times in eight a value the option accepts (extreme ones included), else anything: the solve
    itself gets exercised, not only the argument checks."""
    return st.integers(0, 7).flatmap(lambda k: anything if k == 0 else valid)


def positive(lo=1e-300, hi=1e300):
    return st.one_of(st.floats(lo, hi).map(repr), st.sampled_from([repr(lo), repr(hi), "1", "1e-6", "1e6"]))


PRESETS = ["glass", "steel304", "li4sio4", "GLASS", " Steel304 ", "li4sio4 ", "quartz"]
SOLID_KEYS = ["k", "E", "nu", "M", "rho", "cp", "K", "e", "NU", "m", "x", "", " k "]
VALID_SOLID = {"k": "1.2", "E": "63e9", "nu": "0.2", "M": "0.06"}
SOLID_VALUES = {"k": positive(), "E": positive(), "M": positive(), "rho": positive(), "cp": positive(),
                "nu": st.one_of(st.floats(-0.999999, 0.499999).map(repr), st.sampled_from(["-1", "0.5", "0"]))}


@st.composite
def solid_specs(draw):
    kind = draw(st.integers(0, 5))
    if kind == 0:
        return draw(st.sampled_from(PRESETS))
    if kind in (1, 2):  # a spec the parser accepts, with extreme (or out-of-range) values
        spec = dict(VALID_SOLID)
        for key in draw(st.lists(st.sampled_from(sorted(SOLID_VALUES)), max_size=4, unique=True)):
            spec[key] = draw(SOLID_VALUES[key])
        if kind == 2:  # one value replaced by anything
            key = draw(st.sampled_from(sorted(spec)))
            spec[key] = draw(NUMBERS)
        return ",".join(f"{k}={v}" for k, v in draw(st.permutations(list(spec.items()))))
    if kind == 3:  # random keys (missing, unknown, duplicated), random values
        keys = draw(st.lists(st.sampled_from(SOLID_KEYS), max_size=7))
        values = [draw(NUMBERS) for k in keys]
        parts = [f"{k}={v}" if draw(st.booleans()) or not k else f"{k}{v}" for k, v in zip(keys, values)]
        return draw(st.sampled_from([",", ", ", ";", ",,"])).join(parts)
    return draw(GARBAGE)


def choice(valid):
    return mostly(st.sampled_from(valid),
                  st.one_of(st.sampled_from([v.upper() for v in valid] + ["", " ", "-x"]), GARBAGE))


# Values of each option; most are valid, so that the solve is reached.
OPTIONS = {
    "--solid": solid_specs(),
    "--gas": choice(["helium", "air"]),
    "--temperature": mostly(positive(1e-300, 1e300),
                            st.one_of(st.sampled_from(NUMBER_WORDS), st.floats(-1e308, 1e308).map(repr), GARBAGE)),
    "--pressure": mostly(st.one_of(st.just("0"), positive())),
    "--axis": choice(["x", "y", "z"]),
    "--walls": choice(["box", "tangent", "none"]),
    "--solver": choice(["rs", "sa", "jacobi-cg", "direct", "auto"]),
    "--model": choice(["bob", "contact-radius", "auto"]),
    "--tol": mostly(st.one_of(st.sampled_from(["1e-10", "1e-6", "1e-2", "0.5", "0.999999", "1e-300", "5e-324"]),
                              st.floats(1e-300, 0.999999).map(repr))),
    "--delta-t": mostly(positive()),
    "--auto-tolerance": mostly(st.one_of(st.sampled_from(["0.01", "0.5", "1e-300", "0.999999"]),
                                         st.floats(1e-300, 0.999999).map(repr))),
    "--max-overlap": mostly(st.one_of(st.sampled_from(["0.1", "0.3", "0.05", "1e-300", "0.999999"]),
                                      st.floats(1e-300, 0.999999).map(repr))),
    "--frame": mostly(st.sampled_from(["-1", "0", "-2", "1"]),
                      st.one_of(st.sampled_from(["1.5", "x", "99999999999999999999", "-99999999999999999999"]),
                                st.integers().map(str), GARBAGE)),
}
FLAGS = ["--json", "--audit", "--no-smoluchowski"]
EXTRA = st.one_of(st.sampled_from(["--json", "--", "-", "--solid", "--tol", "--bogus", "-x", "keff", "extra.dump",
                                   "--pressure=5", "--axis=z", "--walls=none", "--max-overlap=0.3", "-1", "--frame",
                                   "--he", "-h"]),
                  GARBAGE)


@st.composite
def keff_argv(draw, files):
    walled, cell, *others = files
    path = draw(mostly(st.sampled_from([walled, cell]), st.sampled_from(others)))
    argv = ["keff", path]
    opts = draw(st.lists(st.sampled_from(sorted(OPTIONS)), max_size=7, unique=True))
    options = dict(OPTIONS)
    if path == cell:  # the fully periodic cell needs --walls none
        options["--walls"] = mostly(st.just("none"), OPTIONS["--walls"])
        if "--walls" not in opts:
            opts.append("--walls")
    pairs = [[o, draw(options[o])] for o in opts]
    pairs += [[f] for f in draw(st.lists(st.sampled_from(FLAGS), max_size=3, unique=True))]
    pairs = draw(st.permutations(pairs))
    for p in pairs:
        if len(p) == 2 and draw(st.integers(0, 9)) == 0:
            argv.append(f"{p[0]}={p[1]}")
        else:
            argv.extend(p)
    if draw(st.integers(0, 5)) == 0:
        argv.extend(draw(st.lists(EXTRA, min_size=1, max_size=3)))
    if draw(st.booleans()):
        argv.append("--json")
    return argv


@FUZZ
@given(data=st.data())
def test_keff_arguments_fuzz(packings, data):
    argv = data.draw(keff_argv(packings), label="argv")
    rc, _, _ = check_invariant(argv)
    TALLY["accepted" if rc == 0 else "refused"] += 1


@pytest.fixture(scope="module", autouse=True)
def _write_tally():
    yield
    if TALLY_PATH:
        with open(TALLY_PATH, "w") as fh:
            json.dump({"cases": sum(TALLY.values()), "accepted": TALLY["accepted"], "refused": TALLY["refused"]}, fh)


# ------------------------------------------------------------------------------------------- fixed cases
@pytest.mark.parametrize("extra", [
    ["--pressure", "nan"], ["--pressure", "-inf"], ["--temperature", "0"], ["--temperature", "inf"],
    ["--tol", "0"], ["--tol", "1"], ["--tol", "nan"], ["--delta-t", "-1"], ["--delta-t", "inf"],
    ["--auto-tolerance", "0"], ["--auto-tolerance", "2"], ["--max-overlap", "0"], ["--max-overlap", "inf"],
    ["--max-overlap", "1.5"], ["--frame", "1.5"], ["--axis", "w"], ["--bogus"], [],
])
def test_bad_options_are_one_line_with_help_hint(packings, extra):
    argv = ["keff"] + ([packings[0]] if extra else []) + extra
    rc, out, err = check_invariant(argv)
    assert rc == 2 and out == ""
    opt = extra[0] if extra else "packing"
    assert opt in err and "(see netheat keff --help)" in err and "usage:" not in err


def test_help_and_version_exit_zero():
    rc, out, _ = run_cli(["keff", "--help"])
    assert rc == 0 and "--max-overlap" in out
    rc, out, _ = run_cli(["--version"])
    assert rc == 0 and out.startswith("netheat ")
    rc, _, err = run_cli(["bogus"])
    assert rc == 2 and err.count("\n") == 1 and "(see netheat --help)" in err


# ---------------------------------------------------------------------- failures the fuzzer found (now fixed)
def test_fuzz_found_air_at_huge_temperature(packings):
    rc, _, err = check_invariant(["keff", packings[0], "--gas", "air", "--temperature", "1e300"])
    assert rc == 2 and "temperature" in err


def test_fuzz_found_solid_duplicate_key(packings):
    rc, _, err = check_invariant(["keff", packings[0], "--solid", "k=1.2,E=63e9,nu=0.2,M=0.06,k=500"])
    assert rc == 2 and "duplicate" in err


def test_fuzz_found_huge_molar_mass(packings):
    rc, _, err = check_invariant(["keff", packings[0], "--solid", "k=1.2,E=63e9,nu=0.2,M=1e300"])
    assert rc == 2 and "molar_mass" in err


def test_fuzz_found_solid_less_conductive_than_gas(packings):
    # helium at 293 K: k_g = 0.15 W/m/K; k_s = 0.16 solves, k_s = 0.14 finds 'no conducting path'
    rc, _, err = check_invariant(["keff", packings[0], "--solid", "k=0.14,E=1e9,nu=0.3,M=0.1"])
    assert rc == 2 and "lambda" in err
