"""The schema types verification, solver choices and each preset's robot (the page reads them)."""

from __future__ import annotations

import pytest
from taskstack.hlp.result import Verification
from taskstack.hlp.settings import Method, QPBackend, Regularization, SolverSettings
from taskstack.robot import models
from taskstack.server.api.models import GhostRequest, GhostState, SolverChoice
from taskstack.server.api.routes_session import ROBOT_LABELS, robot_info
from taskstack.server.api.schema import openapi_schema


@pytest.fixture(scope="module")
def schemas() -> dict:
    return openapi_schema()["components"]["schemas"]


def test_verification_is_an_enum_of_the_library_values(schemas: dict) -> None:
    """Verification is published as an enum of exactly the library's values."""
    assert sorted(schemas["Verification"]["enum"]) == sorted(v.value for v in Verification)
    for model in ("SolveResultModel", "StepMessage", "TelemetryRecord"):
        field = schemas[model]["properties"]["verification"]
        refs = [s.get("$ref") for s in field.get("anyOf", [field])]
        assert "#/components/schemas/Verification" in refs, model


def test_the_ghost_message_types_its_solver(schemas: dict) -> None:
    """The ghost's method, regularisation and backend are the enums, not strings."""
    props = schemas["GhostStepMessage"]["properties"]
    assert props["method"] == {"$ref": "#/components/schemas/Method"}
    assert props["regularization"] == {"$ref": "#/components/schemas/Regularization"}
    assert props["qp_backend"] == {"$ref": "#/components/schemas/QPBackend"}


def test_every_scene_has_a_robot_label(schemas: dict) -> None:
    """Each robot model the server simulates has a label, and the preset list types it."""
    assert set(ROBOT_LABELS) == set(models.MODEL_NAMES)
    assert schemas["PresetInfo"]["properties"]["robot"] == {
        "$ref": "#/components/schemas/RobotInfo"
    }
    assert robot_info("dual_iiwa").label == "Dual KUKA iiwa14 (turntable)"
    assert robot_info("some_arm").model_dump() == {"name": "some_arm", "label": "some arm"}


def test_solver_choice_is_the_one_conversion_to_settings() -> None:
    """A request body becomes SolverSettings and back without losing a field."""
    settings = SolverSettings(Method.DT, Regularization.L2, QPBackend.PROXSUITE, 30.0)
    assert SolverChoice.of(settings).to_settings() == settings
    body = GhostRequest.model_validate({"method": "slp"})
    assert body.to_settings() == SolverSettings(Method.SLP, Regularization.L1)
    assert GhostState.of(settings).model_dump() == {"on": True, **settings.to_json()}
    assert GhostState.of(None).on is False
