"""A long straight drive through fmpy: 5 m/s, 1 s of a gentle turn, then both sprockets alike for
3000 s. The yaw rate decays through the subnormal range to zero; the FMU once returned
fmi2Discard ("non-finite state or derivative") at t = 1794 s and gave NaN forces at subnormal r."""

import math


def test_a_3000_s_straight_drive_runs_to_the_end_with_finite_outputs(fmu_path):
    from tvfmu.slave import FMUSlave

    s = FMUSlave(fmu_path, instance_name="long-drive")
    try:
        reals = [v.name for v in s.md.modelVariables
                 if v.type == "Real" and v.causality in ("output", "local")]
        s.set_channels(reals)
        s.reset(start={"u": 5.0})
        omega = 5.0 / 0.3
        h = 0.01
        steps = 300_000
        smallest_r = math.inf
        for k in range(steps):
            if k < 100:
                s.set_inputs(omega * 1.02, omega * 0.98)
            else:
                s.set_inputs(omega, omega)
            s.do_step(h)  # raises on Discard or Error
            if k % 1000 == 0 or k == steps - 1:
                values = dict(zip(reals, s.read()))
                bad = {n: x for n, x in values.items() if not math.isfinite(x)}
                assert not bad, f"t = {s.time}: {bad}"
                if values["r"] != 0.0:
                    smallest_r = min(smallest_r, abs(values["r"]))
        assert abs(s.time - 3000.0) < 1e-6
        assert abs(values["u"] - 5.0) < 1e-6
        # The drive went through the range that failed: r subnormal, or already exactly 0.
        assert smallest_r < 2.2250738585072014e-308 or values["r"] == 0.0, smallest_r
        assert abs(values["turnRadius"]) == 1e6
    finally:
        s.close()
