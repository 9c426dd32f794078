"""Fuzzing the packing readers: every edited file is read exactly or refused with its file and line.

A few hundred cases here (reproducible: derandomized); ``validation/fuzz_readers.py`` runs >= 10,000 and commits
the tally. ``NETHEAT_FUZZ_EXAMPLES`` sets the number of cases per reader.
"""

import os

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from _fuzz_io import CASES, new_workdir

N = int(os.environ.get("NETHEAT_FUZZ_EXAMPLES", "200"))
FUZZ = settings(max_examples=N, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.filter_too_much])
WORKDIR = new_workdir()


@pytest.mark.parametrize("reader", sorted(CASES))
def test_fuzz_reader(reader):
    @FUZZ
    @given(st.data())
    def run(data):
        outcome, detail = CASES[reader](data, WORKDIR)
        assert outcome in ("accepted", "refused"), detail
    run()
