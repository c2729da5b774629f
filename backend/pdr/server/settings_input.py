"""Settings from a client: a partial tree laid over a preset or a base, validated field by field.

Like :func:`pdr.settings.from_dict`, but a failure is an :class:`~.problems.ApiError` (422)
that lists each offending field with its dotted name, what is wrong and its allowed range
(taken from the bounds declared on the field in :mod:`pdr.settings`).
"""

from __future__ import annotations

from pydantic import BaseModel, ValidationError

from .. import settings as settings_mod
from ..settings import Settings
from .problems import ApiError, FieldProblem


def parse_settings(data: object, base: Settings | None = None) -> Settings:
    """Settings from ``data`` (a partial tree) over ``base``, or over the preset it names."""
    if data is None:
        return base or settings_mod.preset("default")
    if not isinstance(data, dict):
        raise ApiError(422, "settings must be a JSON object", field="settings")
    name = data.get("preset")
    if base is None or name is not None:
        name = name if name is not None else "default"
        if not isinstance(name, str) or name not in settings_mod.PRESETS:
            choices = ", ".join(sorted(settings_mod.PRESETS))
            raise ApiError(422, f"settings.preset: unknown preset {name!r}; choose one of "
                           f"{choices}", field="settings.preset")
        base = settings_mod.preset(name)
    merged = settings_mod.merge(base.model_dump(mode="json"), data)
    try:
        return settings_mod.validate_tree(merged)
    except ValidationError as error:
        raise _settings_problem(error) from None


def _settings_problem(error: ValidationError) -> ApiError:
    problems = []
    for item in error.errors():
        loc = tuple(str(p) for p in item["loc"])
        where = ".".join(("settings", *loc))
        if item["type"] == "extra_forbidden":
            message = "unknown setting"
        elif item["type"] == "json_invalid":  # the tree is JSON of JSON: only its depth fails
            message = "nested too deeply to be a settings tree"
        else:
            message = settings_mod.error_message(item)
        problems.append(FieldProblem(field=where, message=message, range=field_range(loc)))
    first = problems[0]
    suffix = f" (allowed: {first.range})" if first.range else ""
    more = f"; and {len(problems) - 1} more" if len(problems) > 1 else ""
    return ApiError(422, f"{first.field}: {first.message}{suffix}{more}", field=first.field,
                    range=first.range, errors=problems)


def field_range(loc: tuple[str, ...]) -> str | None:
    """The allowed bounds of the setting at ``loc`` (``('steps', 'min_interval_s')``)."""
    model: type[BaseModel] = Settings
    info = None
    for part in loc:
        fields = model.model_fields
        if part not in fields:
            return None
        info = fields[part]
        annotation = info.annotation
        if isinstance(annotation, type) and issubclass(annotation, BaseModel):
            model = annotation
    if info is None:
        return None
    low = high = None
    low_open = high_open = False
    for item in info.metadata:
        for attr, is_open in (("ge", False), ("gt", True)):
            if getattr(item, attr, None) is not None:
                low, low_open = getattr(item, attr), is_open
        for attr, is_open in (("le", False), ("lt", True)):
            if getattr(item, attr, None) is not None:
                high, high_open = getattr(item, attr), is_open
    if low is None and high is None:
        return None
    left = "" if low is None else f"{'>' if low_open else '≥'} {low}"
    right = "" if high is None else f"{'<' if high_open else '≤'} {high}"
    return " and ".join(part for part in (left, right) if part)
