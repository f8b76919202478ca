"""The averaging window detected from a run's series (fishway._steady, MSER-5): a transient is cut
off where it ends, a drifting series is called unsettled, the scene's developed_from stays the
earliest start."""

from __future__ import annotations

import numpy as np
import pytest

from fishway import mser_truncation, steady_window

DT = 0.1  # s, the fishway scenes' output interval
T = np.arange(1, 241) * DT  # 24 s of outputs after t = 0


def _transient(tau: float, seed: int, noise: float = 0.02) -> np.ndarray:
    """A spin-up from 0 to 1 with time constant tau (s) plus white noise of std ``noise``."""
    rng = np.random.default_rng(seed)
    return 1.0 - np.exp(-T / tau) + noise * rng.standard_normal(len(T))


@pytest.mark.parametrize("tau", [0.5, 1.0, 2.0])
def test_a_spin_up_is_cut_where_it_has_died_out(tau):
    cuts = np.array([T[mser_truncation(_transient(tau, seed))[0]] for seed in range(40)]) / tau
    # The transient's bias exp(-t / tau) is 0.14 at 2 tau, 15x the standard error of a 5-output
    # batch mean (0.02 / sqrt(5) = 0.009): every cut drops at least that much.  It falls below the
    # batch SE at tau ln(111) = 4.7 tau, where MSER's minimum should sit: the median cut of the
    # 40 noise draws within 3-7 tau (measured 4.5-5.2 tau).  Single cuts go later (MSER
    # over-truncates a noisy series now and then, up to 22 tau measured), never past half the run.
    assert cuts.min() >= 2.0
    assert 3.0 <= np.median(cuts) <= 7.0
    assert cuts.max() * tau <= T[len(T) // 2]


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_drifting_series_is_not_settled(seed):
    rng = np.random.default_rng(seed)
    ramp = T / T[-1] + 0.02 * rng.standard_normal(len(T))  # rises all run long, 50x the noise
    d, mser_ok = mser_truncation(ramp)
    assert not mser_ok and d == 5 * (len(T) // 5 // 2)  # MSER's minimum on the end of its search
    w = steady_window(T, {"q_crest": ramp}, earliest=0.0)
    assert not w["settled"] and w["drift"]["q_crest"]["drift"]


def test_a_stationary_series_is_called_drifting_about_one_time_in_a_hundred():
    rng = np.random.default_rng(0)
    flagged = [not steady_window(T, {"q": 1.0 + 0.05 * rng.standard_normal(len(T))}, 0.0)["settled"]
               for _ in range(400)]
    # The drift test's level is 1 %: of 400 stationary series 4 are expected flagged; 12 (3 %) is
    # 4 binomial standard deviations above that.
    assert sum(flagged) <= 12


def test_too_short_a_series_is_not_settled():
    assert mser_truncation(np.ones(15)) == (0, False)
    assert mser_truncation(np.array([1.0, np.nan] * 20)) == (0, False)
    assert not steady_window(T[:50], {"q": np.ones(50)}, 0.0)["settled"]  # under 6 drift batches


def test_the_search_starts_at_the_latest_series_and_not_before_developed_from():
    fast, slow = _transient(0.5, 1), _transient(2.0, 2)
    w = steady_window(T, {"q_crest": fast, "kinetic_energy": slow}, earliest=0.0)
    assert w["start_s"] == max(w["detected_s"].values()) == w["detected_s"]["kinetic_energy"]
    assert w["settled"] and not any(r["drift"] for r in w["drift"].values())
    late = steady_window(T, {"q_crest": fast}, earliest=18.0)
    assert late["start_s"] == pytest.approx(18.0) and late["detected_s"]["q_crest"] < 18.0
    drifting = steady_window(T, {"q_crest": fast, "kinetic_energy": T / T[-1]}, earliest=0.0)
    assert not drifting["settled"] and drifting["drift"]["kinetic_energy"]["drift"]
