"""Example 2: a stack of your own on a running ``taskstack serve``, over REST with ``httpx``.

Starts from the ``interactive`` preset's scene (two iiwa14, tools 0.54 m apart), replaces its
stack with one written here (``PUT /api/stack``), adds a level and a task to it
(``POST /api/stack/levels``, ``POST /api/stack/tasks``), runs 3 s of simulation step by step and
reads each level's violation from the telemetry. Both tools are sent to the same point: the
safety level (tools vertical, 0.3 m clearance) holds, the left tool (level 2) gets there, the
right one (level 3) stops 0.3 m short. Then ``POST /api/solve`` answers a raw problem document.
Everything a request can refuse comes back as 4xx naming the field (printed here for one).

Run: ``taskstack serve`` in one terminal, then
``.venv/bin/python examples/02_rest_custom_stack.py [--url http://127.0.0.1:8000]``
"""

from __future__ import annotations

import argparse

import httpx

MEETING_POINT = [0.3, 0.15, 0.4]  # [m] world: both tools are sent here
SIM_STEPS = 600  # 3 s at ts = 0.005 s

STACK = {
    "name": "my_stack",
    "robot": "dual_iiwa",
    "solver": {"method": "wlp-adaptive", "regularization": "l1", "ts": 0.005},
    "levels": [
        {"name": "limits", "tasks": [  # level 0: hard
            {"name": "velocity_limits", "type": "joint_velocity_limit", "limit": 0.87},  # rad/s
            {"name": "acceleration_limits", "type": "joint_acceleration_limit", "limit": 2.6},
            {"name": "position_limits", "type": "joint_position_limit",
             "brake_acceleration": 2.6},  # [rad/s²] brake before a joint limit, within the 2.6
        ]},
        {"name": "safety", "tasks": [
            {"name": "left_vertical", "type": "frame_angular_velocity", "frame": "left_tool",
             "axes": "xy", "reference": "world"},
            {"name": "right_vertical", "type": "frame_angular_velocity", "frame": "right_tool",
             "axes": "xy", "reference": "world"},
            {"name": "clearance", "type": "collision_avoidance", "frame_a": "left_tool",
             "frame_b": "right_tool", "d_min": 0.3, "gain": 5.0},  # [m], [1/s]
        ]},
        {"name": "left_reach", "tasks": [
            {"name": "left_reach", "type": "frame_position", "frame": "left_tool",
             "target": MEETING_POINT, "gain": 2.0},
        ]},
    ],
}  # fmt: skip
RIGHT_REACH = {"name": "right_reach", "type": "frame_position", "frame": "right_tool",
               "target": MEETING_POINT, "gain": 2.0}  # fmt: skip
PROBLEM = {  # a raw problem document, as `taskstack solve` reads it
    "n": 2,
    "bounds": {"lb": [-1, -1], "ub": [1, 1]},
    "levels": [
        {"name": "x0 = 0.5", "A": [[1, 0]], "lb": [0.5], "ub": [0.5]},
        {"name": "x0 + x1 = 2", "A": [[1, 1]], "lb": [2], "ub": [2]},
    ],
}


def checked(reply: httpx.Response) -> dict:
    """The JSON of a 2xx reply; otherwise stop with the server's message (it names the field)."""
    if reply.is_error:
        raise SystemExit(f"{reply.request.method} {reply.url.path}: {reply.status_code} "
                         f"{reply.json()['message']}")  # fmt: skip
    return reply.json()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--url", default="http://127.0.0.1:8000", help="the taskstack API")
    url = parser.parse_args().url
    with httpx.Client(base_url=url, timeout=30) as api:
        checked(api.post("/api/sim/pause"))  # then step by step: a reproducible run
        checked(api.post("/api/session/preset", json={"name": "interactive"}))  # from t = 0
        edits = [
            ("GET", "/api/stack", None),
            ("PUT", "/api/stack", STACK),
            ("POST", "/api/stack/levels", {"name": "right_reach"}),
            ("POST", "/api/stack/tasks", {"level": 3, "task": RIGHT_REACH}),
        ]
        for verb, path, body in edits:
            reply = checked(api.request(verb, path, json=body))
            levels = [lv["name"] for lv in reply["document"]["levels"]]
            print(f"{verb:<4} {path:<17} -> {reply['document']['name']!r} version "
                  f"{reply['version']}, levels {levels}")  # fmt: skip
        bad = api.post(
            "/api/stack/tasks",
            json={"level": 3, "task": {**RIGHT_REACH, "name": "typo", "frame": "right_toll"}},
        )
        print(f"a refused edit: {bad.status_code} {bad.json()['message']}")

        status = checked(api.post("/api/sim/step", json={"n": SIM_STEPS}))
        records = checked(api.get("/api/telemetry", params={"last": SIM_STEPS}))["records"]
        answered = [r for r in records if r["ok"]]  # a step past its time budget has no answer
        last = answered[-1]
        print(
            f"\nafter {SIM_STEPS} steps (t = {status['t']:.2f} s), stack version "
            f"{status['version']}: {len(answered)} solved, the last at t = {last['t']:.3f} s:"
        )
        print(f"  {'level':<16} violation (task units, ℓ1)")
        for name, v in zip(last["levels"], last["violations"], strict=True):
            print(f"  {name:<16} {v:.3e}")
        for pair, d in last["distances"].items():
            print(f"  distance {pair}: {d:.4f} m")
        checked(api.post("/api/sim/resume"))

        options = {"method": "wlp-adaptive", "regularization": "l1"}
        result = checked(api.post("/api/solve", json=PROBLEM, params=options))
        print(
            f"\nPOST /api/solve: status {result['status']}, x = {result['x']}, "
            f"verification {result['verification']}"
        )
        for name, v in zip(result["levels"], result["violations"], strict=True):
            print(f"  {name:<16} {v:.3e}")


if __name__ == "__main__":
    main()
