"""The failure motion read in chunks equals the one read step by step (issue 21).

:func:`fracgrasp.physics.failure_motion.simulate_failure_motion` steps MuJoCo :data:`LOG_EVERY` steps
at a time, finds the first step at which the run ends for all of them at once, and steps a chunk
where one ends again from a saved state.  The steps are the same whatever the chunk, so a chunk of
one step (every step decided as it comes) must end every run at the same step, with the same
outcome, rotation and joint reaction, and log the same samples.
"""

from __future__ import annotations

import numpy as np
import pytest

from fracgrasp.physics import failure_motion as fm


@pytest.mark.parametrize(  # steel: 3.8 s
    "name, quality, outcome",
    [pytest.param("steel", 3.0, "broke", marks=pytest.mark.slow), ("wood", 0.3, "slipped")],
)
def test_a_chunk_of_one_step_ends_every_run_where_the_chunks_do(
    monkeypatch, name, quality, outcome
):
    case = fm.paper_case(name, quality)
    chunked = fm.run_case(case)["result"]
    monkeypatch.setattr(fm, "LOG_EVERY", 1)
    stepwise = fm.run_case(case)["result"]
    assert chunked.outcome == stepwise.outcome == outcome
    assert chunked.reason == stepwise.reason
    assert chunked.angle == stepwise.angle
    np.testing.assert_array_equal(chunked.moment, stepwise.moment)
    # every 20th sample of the one-step log is the chunked log's, and both end on the same sample
    times = [r["time_s"] for r in stepwise.rows]
    assert [r["time_s"] for r in chunked.rows[:-1]] == times[19::20][: len(chunked.rows) - 1]
    assert chunked.rows[-1] == stepwise.rows[-1]
