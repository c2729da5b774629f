"""What a recording's folder or file name says about it (placement, disturbance)."""

from __future__ import annotations

#: Name fragments (lower case) and the placement each names, in the project's vocabulary.
_PLACEMENTS = (("frontpocket", "front-pocket"), ("backpocket", "back-pocket"),
               ("inhand", "hand"))


def placement_from_name(name: str) -> str:
    """``front-pocket``, ``back-pocket`` or ``hand`` when ``name`` says so, else ``unknown``.

    >>> placement_from_name("Pixel_Jamie_Hard_FrontPocket_1")
    'front-pocket'
    """
    lowered = name.lower()
    for fragment, placement in _PLACEMENTS:
        if fragment in lowered:
            return placement
    return "unknown"


def name_tokens(name: str) -> list[str]:
    """The ``_``-separated parts of a name, e.g. ``["Jakob", "Nexus5", "Dist", ...]``."""
    return [token for token in name.split("_") if token]


def placement_note(placement: str, folder: str) -> str:
    """What a note says of a placement read from a folder name."""
    if placement == "unknown":
        return f"Placement unknown: the folder name {folder!r} names none"
    return f"Placement {placement!r} from the folder name {folder!r}"
