"""Bounded schemathesis run against /openapi.json: no 5xx, every reply as documented.

Every operation of the schema is fuzzed with positive and negative cases (``MAX_EXAMPLES``
each, derandomised) through the ASGI app, with the checks not_a_server_error,
status_code_conformance, content_type_conformance and response_schema_conformance. (Driven
from one test rather than schemathesis' pytest plugin, whose sub-tests do not run on pytest 9.)
The live simulation must still run at the end.
"""

from __future__ import annotations

import time
from collections import Counter

import schemathesis
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis.errors import Unsatisfiable
from schemathesis import GenerationMode
from schemathesis.checks import (
    content_type_conformance,
    not_a_server_error,
    response_schema_conformance,
    status_code_conformance,
)
from taskstack.server.api import create_app
from taskstack.server.live import LiveClient

MAX_EXAMPLES = 15  # per operation and generation mode
CHECKS = [
    not_a_server_error,
    status_code_conformance,
    content_type_conformance,
    response_schema_conformance,
]


def fuzz(schema, operation, mode: GenerationMode, status: Counter[int]) -> list[str]:
    failures: list[str] = []

    @settings(
        max_examples=MAX_EXAMPLES,
        deadline=None,
        suppress_health_check=list(HealthCheck),
        derandomize=True,
        database=None,
        phases=[Phase.explicit, Phase.generate],
    )
    @given(case=operation.as_strategy(generation_mode=mode))
    def run(case: schemathesis.Case) -> None:
        try:
            response = case.call_and_validate(checks=CHECKS)
        except Exception as err:  # keep going: report every failing operation
            failures.append(f"{operation.label} [{mode.value}]: {type(err).__name__}: {err}")
            return
        status[response.status_code] += 1

    try:
        run()
    except Unsatisfiable:  # negative mode of an operation without inputs: nothing to break
        assert mode == GenerationMode.NEGATIVE, operation.label
    return failures


def test_openapi_fuzzing_no_5xx_no_mismatch() -> None:
    live = LiveClient("dual_arm_assembly")
    try:
        schema = schemathesis.openapi.from_asgi("/openapi.json", create_app(live=live))
        status: Counter[int] = Counter()
        failures: list[str] = []
        operations = [r.ok() for r in schema.get_all_operations()]
        assert len(operations) >= 25
        t0 = time.perf_counter()
        for op in operations:
            for mode in (GenerationMode.POSITIVE, GenerationMode.NEGATIVE):
                failures += fuzz(schema, op, mode, status)
        elapsed = time.perf_counter() - t0
        total = sum(status.values())
        print(f"\nschemathesis: {len(operations)} operations, {total} checked calls in "
              f"{elapsed:.1f} s, status codes {dict(sorted(status.items()))}")  # fmt: skip
        assert not failures, "\n".join(failures[:20])
        assert total >= 10 * len(operations)
        assert not any(code >= 500 for code in status)
        live.resume()
        t1 = live.status().t
        time.sleep(0.3)
        assert live.running and live.status().t > t1  # the simulation survived it all
    finally:
        live.stop()
