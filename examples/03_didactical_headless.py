"""Example 3: the didactical preset's priority switches, simulated headless.

One iiwa14; every task is a target for the flange's linear velocity (vx, vy) [m/s]: S1 = (0.2,
0.2), S2 = (−0.1, −0.1), S3 = (0, 0). The preset's timeline reorders them: S1 ≻ S2 ≻ S3 for
0–1 s, S2 ≻ S1 ≻ S3 for 1–2 s, S1 and S2 tied in one level ≻ S3 for 2–3 s, then vy = 0 ≻ vx = 1
(the arm stretches toward a singularity). Hard: |q̇| ≤ 50 °/s and |q̈| ≤ 60 °/s², so a new
order takes a while to be met. This is the code path of ``taskstack run didactical --headless``
(``run_preset``: a MuJoCo simulation, one solve per 5 ms step); per segment it prints each
level's ℓ1 violation [m/s] at the segment's first and last step and the commanded flange
velocity at its end. The top level wins: met exactly once the arm has accelerated (in 0–1 s
until a joint reaches 50 °/s), the levels below keep what is left; the tie of two conflicting
targets ends at its least ℓ1 violation, 0.6 (|0.2 − v| + |v + 0.1| ≥ 0.3 per axis).

Run: ``.venv/bin/python examples/03_didactical_headless.py``
"""

from __future__ import annotations

from itertools import groupby

from taskstack.server.sim.headless import load_target, run_preset

MET = 1e-9  # [m/s] a level at most this violated is met


def main() -> None:
    preset = load_target("didactical")  # a preset name, or a .yaml/.json file
    run = run_preset(preset)  # the stack's own solver settings (wlp, ℓ1)
    print(f"{preset.name}: {run.metrics.steps} steps of {run.metrics.ts} s, "
          f"{run.metrics.method}+{run.metrics.regularization}, "
          f"{run.metrics.failures} failed solves")  # fmt: skip

    for segment, group in groupby(run.records, key=lambda r: r.segment):
        records = list(group)
        first, last = records[0], records[-1]
        levels = [n for n in last.level_names if n != "regularization"]
        met = [t.t for t in records if t.violations[0] <= MET]
        when = f"first met at t = {met[0]:.3f} s" if met else "never met"
        print(f"\nsegment {segment}: t = {first.t:.2f}–{last.t + run.metrics.ts:.2f} s, "
              f"order {' > '.join(levels)}; top level {levels[0]} {when}")  # fmt: skip
        print(f"  {'level':<12} {'at start':>10} {'at end':>10}")
        for k, name in enumerate(levels):
            print(f"  {name:<12} {first.violations[k]:10.3e} {last.violations[k]:10.3e}")
        vx, vy, _ = last.frame_velocity_cmd["flange"]
        print(f"  flange velocity at the end: vx = {vx:+.4f}, vy = {vy:+.4f} m/s")


if __name__ == "__main__":
    main()
