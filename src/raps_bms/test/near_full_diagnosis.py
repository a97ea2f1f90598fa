"""Where the SOC estimator's NEES near a full pack came from (issue 25 item 9): measurements, not a test.

    python src/raps_bms/test/near_full_diagnosis.py [nees|wake|paths|first-grid|starts|all]

``paths`` and ``first-grid`` measure the grid update (raps_bms.soc_grid) the mixture along SOC
(raps_bms.soc_mixture) replaced: run them on commit b489444 (``git show b489444:<this file>``, with that
commit's source). ``nees``, ``wake`` and ``starts`` run on any version.

Runs the interpreted source (src/raps_bms first on sys.path) so that the update paths can be counted;
the numbers are those of the compiled build. The packs are test_soc_estimator's: real_pack(draw seed 1)
started at 94-98 %, BmsParams(seed=100 + run), 1 s steps of BLOCK_W.

  nees        time-mean NEES of the 20 packs, at t = 0, 1, 10, 60 s and by window; with the real pack
              equal to the datasheet and no sensor offset (no model mismatch); with no random walks.
  wake        NEES of the wake-up estimate alone over 400 draws, truth near full and over a wide range.
  paths       the change of NEES at each voltage update, summed per pack, by path (grid or linearised).
  first-grid  what the first grid updates after the wake-up do: the coupling ratio of soc_grid's
              d-along-the-OCV-curve (P_sd / P_ss / OCV'(m); the rest reading gives -share = -0.99),
              the prior's mass above SOC 1, and the move of the estimate against its σ and the truth.
  starts      test_a_30_percent_wrong_start's two starts over noise seeds 0-19: inside 3 σ throughout.
"""
import math
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE.parent), str(HERE)]

import numpy as np  # noqa: E402

import raps_bms.soc_estimator as se  # noqa: E402
from raps_bms.battery_pack import BatteryParams  # noqa: E402
from raps_bms.bms import Bms, BmsParams  # noqa: E402
from raps_core import signals  # noqa: E402
from test_soc_estimator import BLOCK_W, FLOW, real_pack, shift  # noqa: E402

NEAR_FULL = (0.94, 0.98)
PATH = {"grid": False}
GRID_LOG: list[tuple[float, float, float, float, float, float]] = []


def _count_grid(original):
    def counted(self, *args):
        PATH["grid"] = True
        return original(self, *args)
    return counted


def _log_grid(original):
    def logged(point, ocv, soc, cov, idx, y_mean, current_a, voltage_v, r_meas):
        p_ss = cov[0]
        lo, hi = max(soc - 1e-4, 0.0), min(soc + 1e-4, 1.0)
        ratio = cov[idx[0][2]] / p_ss / ((ocv(hi) - ocv(lo)) / (hi - lo))
        above = 0.5 * math.erfc((1.0 - soc) / math.sqrt(2.0 * p_ss))
        out = original(point, ocv, soc, cov, idx, y_mean, current_a, voltage_v, r_meas)
        GRID_LOG.append((ratio, above, soc, math.sqrt(p_ss), out[0], math.sqrt(out[2][0])))
        return out
    return logged


if hasattr(se, "grid_update"):
    se.SocEstimator._update_on_grid = _count_grid(se.SocEstimator._update_on_grid)
    se.grid_update = _log_grid(se.grid_update)


def packs(n=20, soc_range=NEAR_FULL, draw_seed=1, perfect=False, **bms):
    rng = np.random.default_rng(draw_seed)
    for run in range(n):
        pack, bias = real_pack(rng, BmsParams(), soc_range)
        pack["resistance_deviation"] = max(pack["resistance_deviation"], -0.45)
        if perfect:
            pack.update(capacity_deviation=0.0, resistance_deviation=0.0, ocv_offset_v=0.0)
            bias = 0.0
        yield run, Bms(BatteryParams(**pack), BmsParams(seed=100 + run, current_bias_a=bias, **bms))


def nees_report(label, **kwargs):
    runs = [shift(bms, 1200) for _, bms in packs(**kwargs)]
    m = np.mean([e ** 2 / s ** 2 for e, s, _, _ in runs], axis=0)
    err = np.concatenate([e for e, _, _, _ in runs])
    print(f"{label:34s} time-mean NEES {m.mean():.2f} | t0 {m[0]:.2f} t1 {m[1]:.2f} t10 {m[10]:.2f} "
          f"t60 {m[60]:.2f} | 60-600 s {m[60:600].mean():.2f}, 600-1200 s {m[600:].mean():.2f} | "
          f"mean error {100 * err.mean():+.2f} %, rms {100 * np.sqrt(np.mean(err ** 2)):.2f} %")


def nees():
    nees_report("near full (the test)")
    nees_report("near full, no model mismatch", perfect=True)
    nees_report("near full, no random walks", ekf_bias_walk_std_a_per_sqrt_s=0.0,
                ekf_ocv_offset_walk_std_v_per_sqrt_s=0.0, ekf_resistance_walk_std_ohm_per_sqrt_s=0.0,
                ekf_polarisation_walk_std_per_sqrt_s=0.0)


def wake():
    for soc_range in (NEAR_FULL, (0.85, 0.94), (0.3, 0.9), (0.15, 1.0)):
        e, v = [], []
        for _, bms in packs(400, soc_range, draw_seed=5):
            state = bms.initial_state()
            e.append(state.estimator.soc - bms.pack.soc(state.pack))
            v.append(state.estimator.p_ss)
        e, v = np.array(e), np.array(v)
        print(f"wake-up, truth in {soc_range}: NEES {np.mean(e ** 2 / v):.2f}, mean error {100 * e.mean():+.2f} %, "
              f"rms error {100 * np.sqrt(np.mean(e ** 2)):.2f} %, rms σ {100 * np.sqrt(v.mean()):.2f} %")


def paths():
    acc: dict[tuple[str, str], list[float]] = {}
    n = 0
    for _, bms in packs():
        n += 1
        state = bms.initial_state()
        previous = (state.estimator.soc - bms.pack.soc(state.pack)) ** 2 / state.estimator.p_ss
        for k in range(1200):
            PATH["grid"] = False
            state, out = bms.step(state, drive_state=signals.DriveState(dc_power_w=BLOCK_W[k % len(BLOCK_W)]),
                                  power_flow=FLOW, dt_s=1.0)
            value = out.soc_error ** 2 / out.soc_estimate_std ** 2
            key = ("0-10 s" if k < 10 else "10-60 s" if k < 60 else "60-1200 s", "grid" if PATH["grid"] else "linear")
            acc.setdefault(key, [0, 0.0])
            acc[key][0] += 1
            acc[key][1] += value - previous
            previous = value
    for key in sorted(acc):
        print(f"{key[0]:10s} {key[1]:6s}: {acc[key][0]:6d} updates, NEES change {acc[key][1] / n:+.3f} per pack")


def first_grid():
    rows = []
    for run, bms in packs():
        state = bms.initial_state()
        GRID_LOG.clear()
        for k in range(10):
            state, out = bms.step(state, drive_state=signals.DriveState(dc_power_w=BLOCK_W[k]), power_flow=FLOW,
                                  dt_s=1.0)
        if GRID_LOG:
            ratio, above, s0, sd0, _, _ = GRID_LOG[0]
            s1, sd1 = GRID_LOG[-1][4], GRID_LOG[-1][5]
            rows.append((ratio, above, (s1 - s0) / sd0, sd1 / sd0, float((out.soc - s0) * (s1 - s0) > 0)))
            print(f"pack {run:2d}: {len(GRID_LOG)} grid updates in 10 s; ratio {ratio:+.2f}, mass above SOC 1 "
                  f"{above:.3f}; {s0:.4f} ± {sd0:.4f} -> {s1:.4f} ± {sd1:.4f} (truth {out.soc:.4f})")
    r = np.array(rows)
    print(f"{len(r)} of 20 packs: ratio {r[:, 0].mean():+.2f}, mass above 1 {r[:, 1].mean():.3f}, move "
          f"{r[:, 2].mean():+.2f} σ, σ x {r[:, 3].mean():.2f}, towards the truth in {int(r[:, 4].sum())}")


def starts():
    for error in (-0.3, 0.3):
        worst = []
        for seed in range(20):
            bms = Bms(BatteryParams(), BmsParams(initial_soc_error=error, ekf_initial_soc_std=0.3, seed=seed))
            e, s, _, _ = shift(bms, 600)
            worst.append(float(np.max(np.abs(e) / s)))
        print(f"start {error:+.0%}: inside 3 σ throughout in {sum(w <= 3.0 for w in worst)} of 20 seeds; "
              f"worst |e|/σ median {np.median(worst):.2f}, max {max(worst):.2f}")


if __name__ == "__main__":
    jobs = {"nees": nees, "wake": wake, "paths": paths, "first-grid": first_grid, "starts": starts}
    if not hasattr(se, "grid_update"):
        del jobs["paths"], jobs["first-grid"]
    for name in (jobs if sys.argv[1:] in ([], ["all"]) else sys.argv[1:]):
        jobs[name]()
