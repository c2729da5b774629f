"""Map images: which kind an upload is (by its bytes, not its name) and its size in pixels.

PNG and JPEG sizes come from their headers; an SVG's from its ``width``/``height`` (in px or
without unit) or else its ``viewBox``. SVG with a DOCTYPE or entities is refused (no entity
expansion), and whatever is not one of the three kinds is a 415.
"""

from __future__ import annotations

import math
import re
import struct
from dataclasses import dataclass
from xml.parsers import expat

from .problems import ApiError


@dataclass(frozen=True)
class ImageInfo:
    media_type: str
    extension: str
    width: int
    height: int


def inspect_image(data: bytes) -> ImageInfo:
    """Kind and size of the image in ``data``; 415 or 422 when it is not a usable image."""
    if data.startswith(b"\x89PNG\r\n\x1a\n"):
        return _png(data)
    if data.startswith(b"\xff\xd8"):
        return _jpeg(data)
    head = data[:2048].removeprefix(b"\xef\xbb\xbf").lstrip().lower()  # a UTF-8 BOM may lead
    if head.startswith((b"<?xml", b"<svg", b"<!--")) and b"<svg" in data[:65536].lower():
        return _svg(data)
    raise ApiError(415, "the image must be SVG, PNG or JPEG", field="image")


def _png(data: bytes) -> ImageInfo:
    if len(data) < 24 or data[12:16] != b"IHDR":
        raise ApiError(422, "a PNG without its IHDR header", field="image")
    width, height = struct.unpack(">II", data[16:24])
    return _sized("image/png", "png", width, height)


def _jpeg(data: bytes) -> ImageInfo:
    pos = 2
    while pos + 9 < len(data):
        if data[pos] != 0xFF:
            break
        marker = data[pos + 1]
        if marker in (0xD8, 0x01) or 0xD0 <= marker <= 0xD7:
            pos += 2
            continue
        (length,) = struct.unpack(">H", data[pos + 2:pos + 4])
        if 0xC0 <= marker <= 0xCF and marker not in (0xC4, 0xC8, 0xCC):
            height, width = struct.unpack(">HH", data[pos + 5:pos + 9])
            return _sized("image/jpeg", "jpg", width, height)
        pos += 2 + length
    raise ApiError(422, "a JPEG whose size cannot be found (no frame header)", field="image")


_DECLARATION = re.compile(rb"<!(doctype|entity)", re.IGNORECASE)
_LENGTH = re.compile(r"^\s*([0-9]*\.?[0-9]+)\s*(px)?\s*$")


def _svg(data: bytes) -> ImageInfo:
    if _DECLARATION.search(data):
        raise ApiError(422, "SVG with a DOCTYPE or entity declarations is not accepted",
                       field="image")
    tag, attributes = _svg_root(data)
    if not tag.endswith("svg"):
        raise ApiError(422, "the XML's root element is not <svg>", field="image")
    width, height = _svg_length(attributes.get("width")), _svg_length(attributes.get("height"))
    if width is None or height is None:
        box = (attributes.get("viewBox") or "").replace(",", " ").split()
        try:
            width, height = float(box[2]), float(box[3])
        except (IndexError, ValueError):
            raise ApiError(422, "the SVG gives neither width and height in px nor a viewBox",
                           field="image") from None
    if not (math.isfinite(width) and math.isfinite(height)):
        raise ApiError(422, f"the SVG's size ({width} x {height}) is not a pair of finite "
                       "numbers", field="image")
    return _sized("image/svg+xml", "svg", round(width), round(height))


def _svg_root(data: bytes) -> tuple[str, dict[str, str]]:
    """The root element's name and attributes of a well-formed XML document. The whole
    document is checked, but no tree is built: one of 16 MB of elements would take some
    20 times its size and seconds (expat is told of the first element only)."""
    parser = expat.ParserCreate(namespace_separator="}")
    root: list[tuple[str, dict[str, str]]] = []

    def start(name: str, attributes: dict[str, str]) -> None:
        root.append((name, attributes))
        parser.StartElementHandler = None  # the rest is only checked

    parser.StartElementHandler = start
    try:
        parser.Parse(data, True)
    except expat.ExpatError as error:
        raise ApiError(422, f"the SVG is not well-formed XML: {error}", field="image",
                       line=error.lineno, column=error.offset + 1) from None
    except (LookupError, ValueError) as error:  # its declaration names an encoding expat lacks
        raise ApiError(422, f"the SVG's encoding cannot be read ({error}); save it as UTF-8",
                       field="image") from None
    if not root:  # cannot be: a well-formed document has a root element
        raise ApiError(422, "the SVG has no root element", field="image")
    return root[0]


def _svg_length(text: str | None) -> float | None:
    match = _LENGTH.match(text or "")
    return float(match.group(1)) if match else None


def _sized(media_type: str, extension: str, width: int, height: int) -> ImageInfo:
    if not (0 < width <= 100_000 and 0 < height <= 100_000):
        raise ApiError(422, f"image size {width} x {height} px is not usable (1 to 100000)",
                       field="image")
    return ImageInfo(media_type, extension, width, height)
