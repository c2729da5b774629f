"""Schema-driven fuzzing of the REST API (schemathesis against the OpenAPI schema).

Every operation gets a few generated requests, valid ones and invalid ones, with the
operator token, against the real server: none may answer 5xx, and every answer must be
what the schema documents (status code, content type, body schema). Schema-valid requests
may still be refused with 4xx (an uploaded file's content, a name that exists), so
``positive_data_acceptance`` is left out. (Driven by hand rather than by
``schemathesis.pytest.from_fixture``, whose subtests do not run on pytest 9.2.)
"""

from __future__ import annotations

import shutil
import time
import warnings
from pathlib import Path
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis.errors import Unsatisfiable

with warnings.catch_warnings():
    warnings.simplefilter("ignore", DeprecationWarning)
    import schemathesis
    from schemathesis import GenerationMode
    from schemathesis.checks import not_a_server_error, positive_data_acceptance

#: Generated requests per operation and generation mode.
EXAMPLES = 4


def fuzz(operation: Any, mode: GenerationMode, headers: dict[str, str],
         path_parameters: dict[str, str] | None = None) -> None:
    @given(case=operation.as_strategy(generation_mode=mode, path_parameters=path_parameters))
    @settings(max_examples=EXAMPLES, deadline=None, database=None, derandomize=True,
              suppress_health_check=list(HealthCheck))
    def check(case: Any) -> None:
        case.call_and_validate(headers=headers, timeout=10,
                               additional_checks=[not_a_server_error],
                               excluded_checks=[positive_data_acceptance])

    try:
        check()
    except Unsatisfiable:
        assert mode is GenerationMode.NEGATIVE  # nothing in it can be made invalid


def test_no_server_errors(configure: Any, live_server_for: Any, auth: dict[str, str],
                          demo_path: Path, tmp_path: Path) -> None:
    bundled = tmp_path / "bundled"
    (bundled / "profiles").mkdir(parents=True)
    shutil.copy(demo_path, bundled)
    (bundled / "profiles" / "anna.json").write_text('{"step_length": {"k": 0.5}}')
    # a port pattern that matches nothing: generated requests must not open real devices
    server = live_server_for(configure(device_ports=r"^/nonexistent/.+$",
                                       bundled_recordings=bundled,
                                       bundled_maps=demo_path.parents[1] / "maps"))
    schema = schemathesis.openapi.from_url(f"{server.http}/api/openapi.json")
    started = time.perf_counter()
    known = known_ids(server.http)
    operations = sorted((result.ok() for result in schema.get_all_operations()),
                        key=lambda op: op.method.upper() == "DELETE")  # deletes last
    assert len(operations) >= 25
    for operation in operations:
        for mode in GenerationMode:
            fuzz(operation, mode, auth)  # ids that do not exist
        names = [p.name for p in operation.path_parameters]
        if names and all(name in known for name in names):
            fuzz(operation, GenerationMode.POSITIVE, auth, {n: known[n] for n in names})
    print(f"fuzzed {len(operations)} operations in {time.perf_counter() - started:.1f} s")


def known_ids(base: str) -> dict[str, str]:
    """Ids of the bundled recording, map and profile, to fuzz bodies and queries on."""
    import httpx

    def first(path: str) -> str:
        listed = httpx.get(f"{base}{path}").json()
        assert listed, path
        ident: str = listed[0]["id"]
        return ident

    return {"rec_id": first("/api/recordings"), "map_id": first("/api/maps"),
            "profile_id": first("/api/profiles")}

