"""Instructions per closed-loop tick by callgrind (pycoop.benchmarks.instructions).

Reference: callgrind's inclusive counts of the three tick functions over a 2 s seed run, read by
hand from callgrind_annotate during the speed work: 19.6k per tick before the runtime's overhead
work, 15.6k after. The count is exact and
repeatable (no timing), so the test holds it to a band around that and to run-length independence.
Skipped where valgrind is not installed (the bench then reports why)."""
import pytest

from pycoop.benchmarks import instructions as bench_instructions

pytestmark = pytest.mark.skipif(bench_instructions.available() is not None,
                                reason=str(bench_instructions.available()))


def test_seed_tick_instructions_are_counted_and_do_not_depend_on_the_run_length():
    short = bench_instructions.instructions_per_tick("seed", 0.1)
    longer = bench_instructions.instructions_per_tick("seed", 0.2)
    assert short["ticks"] == 100 and longer["ticks"] == 200
    assert 5_000 < short["instructions_per_tick"] < 40_000
    assert longer["instructions_per_tick"] == pytest.approx(short["instructions_per_tick"], rel=0.05)


def test_bad_duration_is_refused():
    with pytest.raises(ValueError, match="duration"):
        bench_instructions.instructions_per_tick("seed", -1.0)
