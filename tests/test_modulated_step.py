"""The modulated current loop at the lowest pulse number of the regime map (f_sw / f_1 = 5)
on an exact average plant written independently of the controller (spec §12)."""

from __future__ import annotations

import numpy as np
import pytest

from pmsm_fcs.modulated import step_response


@pytest.mark.parametrize("ratio", [0.05, 0.1, 0.2, 0.4])
def test_foc_step_is_the_designed_first_order_response(ratio):
    r = step_response(pulse_number=5.0, bandwidth_ratio=ratio)
    assert not r["limited"].any()
    after = r["k"] >= 1
    np.testing.assert_allclose(r["i_q"][after], r["expected"][after], rtol=0, atol=1e-9)
    # Decoupled: the d axis does not move; well damped: no overshoot, monotone.
    assert np.abs(r["i_d"]).max() < 1e-9
    assert r["i_q"].max() <= 4.0 + 1e-9
    assert np.all(np.diff(r["i_q"][after]) >= -1e-12)
    # At k = 1 the step has not acted yet (one period of computation delay).
    assert r["i_q"][1] == pytest.approx(2.0, abs=1e-9)


def test_deadbeat_step_lands_after_the_delay():
    r = step_response(pulse_number=5.0, strategy="deadbeat")
    assert r["i_q"][1] == pytest.approx(2.0, abs=1e-9)
    np.testing.assert_allclose(r["i_q"][2:], 4.0, atol=1e-9)
    assert np.abs(r["i_d"]).max() < 1e-9
