"""Map images: which kind an upload is (by its bytes, not its name) and its size in pixels.

PNG and JPEG sizes come from their headers; an SVG's from its ``width``/``height`` (in px or
without unit) or else its ``viewBox``. SVG with a DOCTYPE or entities is refused (no entity
expansion), and whatever is not one of the three kinds is a 415.
"""

from __future__ import annotations

import math
import re
import struct
import xml.etree.ElementTree as ET
from dataclasses import dataclass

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
    head = data[:2048].lstrip().lower()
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


_LENGTH = re.compile(r"^\s*([0-9]*\.?[0-9]+)\s*(px)?\s*$")


def _svg(data: bytes) -> ImageInfo:
    lowered = data.lower()
    if b"<!doctype" in lowered or b"<!entity" in lowered:
        raise ApiError(422, "SVG with a DOCTYPE or entity declarations is not accepted",
                       field="image")
    try:
        root = ET.fromstring(data)
    except ET.ParseError as error:
        line, column = error.position
        raise ApiError(422, f"the SVG is not well-formed XML: {error}", field="image",
                       line=line, column=column + 1) from None
    except (LookupError, ValueError) as error:  # its declaration names an encoding expat lacks
        raise ApiError(422, f"the SVG's encoding cannot be read ({error}); save it as UTF-8",
                       field="image") from None
    if not root.tag.endswith("svg"):
        raise ApiError(422, "the XML's root element is not <svg>", field="image")
    width, height = _svg_length(root.get("width")), _svg_length(root.get("height"))
    if width is None or height is None:
        box = (root.get("viewBox") or "").replace(",", " ").split()
        try:
            width, height = float(box[2]), float(box[3])
        except (IndexError, ValueError):
            raise ApiError(422, "the SVG gives neither width and height in px nor a viewBox",
                           field="image") from None
    if not (math.isfinite(width) and math.isfinite(height)):
        raise ApiError(422, f"the SVG's size ({width} x {height}) is not a pair of finite "
                       "numbers", field="image")
    return _sized("image/svg+xml", "svg", round(width), round(height))


def _svg_length(text: str | None) -> float | None:
    match = _LENGTH.match(text or "")
    return float(match.group(1)) if match else None


def _sized(media_type: str, extension: str, width: int, height: int) -> ImageInfo:
    if not (0 < width <= 100_000 and 0 < height <= 100_000):
        raise ApiError(422, f"image size {width} x {height} px is not usable (1 to 100000)",
                       field="image")
    return ImageInfo(media_type, extension, width, height)
