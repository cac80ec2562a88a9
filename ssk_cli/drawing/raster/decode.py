"""Raster images (PNG, JPEG, TIFF) decoded by Pillow into one array of colours, safely.

The size is checked from the header before a pixel is decoded (a 20k x 20k image is refused
without allocating it: Pillow's open() reads the header only, and our cap replaces its
decompression-bomb guard, which would refuse a raised --max-pixels), the
EXIF orientation is applied, palettes, 16-bit and alpha images are brought to RGB on white.
"""

from __future__ import annotations

import io
import warnings
from dataclasses import dataclass

import numpy as np

from ... import tolerances
from ...errors import EmptyInputError, InputError, UsageError

#: file suffixes read as raster images
SUFFIXES = (".png", ".jpg", ".jpeg", ".tif", ".tiff")
#: Pillow's decoders we let open a file (no others: each is attack surface)
FORMATS = ("PNG", "JPEG", "TIFF")
_MAGIC = (b"\x89PNG\r\n\x1a\n", b"\xff\xd8\xff", b"II*\x00", b"MM\x00*")


@dataclass
class Picture:
    """A decoded image: ``rgb`` (h, w, 3) float32 sRGB-encoded values in [0, 1], row 0 at the
    top, alpha composited on white; ``dpi`` pixels per inch (stated by the file or
    :data:`~ssk_cli.tolerances.RASTER_DPI`); ``mode`` Pillow's mode as read (for messages)."""

    rgb: np.ndarray
    dpi: float
    mode: str
    format: str

    @property
    def shape(self) -> tuple[int, int]:
        return self.rgb.shape[:2]

    def size_m(self) -> tuple[float, float]:
        """(width, height) in metres at the image's resolution."""
        h, w = self.shape
        return w / self.dpi * 0.0254, h / self.dpi * 0.0254


def is_raster(name: str, data: bytes) -> bool:
    """True when ``name``'s suffix or ``data``'s magic bytes say PNG, JPEG or TIFF."""
    return str(name).lower().endswith(SUFFIXES) or data[:8].startswith(_MAGIC)


def decode(name: str, data: bytes, max_pixels: int = tolerances.RASTER_MAX_PIXELS) -> Picture:
    """The image in ``data`` as a :class:`Picture`.

    Refuses (``UsageError``, naming ``--max-pixels``) an image of more than ``max_pixels``
    pixels from its header alone; a truncated or undecodable file is an ``InputError``.
    Modes: 1/L/P/RGB/CMYK/YCbCr as 8-bit, I;16* and I as 16-bit (/65535), F clipped to [0, 1];
    LA/RGBA/PA and palette transparency are composited on white (in encoded values).
    """
    from PIL import Image, ImageOps, UnidentifiedImageError

    if not data:
        raise EmptyInputError(f"{name} is empty: give a PNG, JPEG or TIFF image")
    if max_pixels < 1:
        raise UsageError(f"--max-pixels must be a positive number of pixels, got {max_pixels}")
    saved = Image.MAX_IMAGE_PIXELS
    try:
        Image.MAX_IMAGE_PIXELS = None  # open() reads the header only; the cap is checked below
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            try:
                image = Image.open(io.BytesIO(data), formats=FORMATS)
            except Image.DecompressionBombError:
                raise _too_big(name, None, max_pixels) from None
            except UnidentifiedImageError:
                raise InputError(f"{name}: not a PNG, JPEG or TIFF image Pillow can read; give one of "
                                 f"{', '.join(SUFFIXES)}") from None
            w, h = image.size
            if w * h > max_pixels:
                raise _too_big(name, (w, h), max_pixels)
            if w < 1 or h < 1:
                raise EmptyInputError(f"{name}: the image has no pixels ({w} x {h})")
            try:
                image.load()
                image = ImageOps.exif_transpose(image)
            except (OSError, SyntaxError, ValueError) as exc:
                raise InputError(f"{name}: the {image.format} image cannot be decoded ({exc}); "
                                 "the file is truncated or damaged: export it again") from None
    finally:
        Image.MAX_IMAGE_PIXELS = saved
    mode = image.mode
    rgb = _to_rgb(image)
    return Picture(rgb=rgb, dpi=_dpi(image), mode=mode, format=str(image.format or "image"))


def _too_big(name: str, size, max_pixels: int) -> UsageError:
    shown = f"{size[0]} x {size[1]} = {size[0] * size[1]:,} pixels" if size else "too many pixels"
    return UsageError(f"{name}: the image has {shown}, over the cap of {max_pixels:,}: scale it down "
                      "or raise --max-pixels (memory grows by ~40 bytes a pixel)")


def _dpi(image) -> float:
    dpi = image.info.get("dpi")
    try:
        value = float(dpi[0])
    except (TypeError, ValueError, IndexError):
        return tolerances.RASTER_DPI
    return value if 10.0 <= value <= 20000.0 else tolerances.RASTER_DPI


def _to_rgb(image) -> np.ndarray:
    """(h, w, 3) float32 encoded RGB in [0, 1], alpha composited on white."""
    mode = image.mode
    if mode in ("I;16", "I;16B", "I;16L", "I;16N", "I"):
        gray = np.asarray(image, dtype=np.float32) / 65535.0
        return np.repeat(np.clip(gray, 0.0, 1.0)[..., None], 3, axis=2)
    if mode == "F":
        gray = np.nan_to_num(np.asarray(image, dtype=np.float32), nan=1.0)
        return np.repeat(np.clip(gray, 0.0, 1.0)[..., None], 3, axis=2)
    has_alpha = mode in ("LA", "RGBA", "PA", "La", "RGBa") or (mode == "P" and "transparency" in image.info) \
        or (mode in ("L", "RGB") and "transparency" in image.info)
    if has_alpha:
        rgba = np.asarray(image.convert("RGBA"), dtype=np.float32) / 255.0
        alpha = rgba[..., 3:4]
        return rgba[..., :3] * alpha + (1.0 - alpha)
    return np.asarray(image.convert("RGB"), dtype=np.float32) / 255.0


_LUT_SIZE = 65536


def _srgb_table() -> np.ndarray:
    v = np.arange(_LUT_SIZE, dtype=np.float64) / (_LUT_SIZE - 1)
    return np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4).astype(np.float32)


def srgb_to_linear(values: np.ndarray) -> np.ndarray:
    """sRGB-encoded values in [0, 1] → linear light (IEC 61966-2-1), through a 16-bit table
    (exact for 8- and 16-bit pixels, within 2e-5 otherwise; 10x faster than the power law)."""
    global _TABLE
    if _TABLE is None:
        _TABLE = _srgb_table()
    v = np.clip(np.asarray(values, dtype=np.float32), 0.0, 1.0)
    v *= _LUT_SIZE - 1
    v += 0.5
    return _TABLE[v.astype(np.uint16)]


_TABLE = None


def linear_to_srgb(values: np.ndarray) -> np.ndarray:
    """Linear light in [0, 1] → sRGB-encoded values."""
    v = np.clip(np.asarray(values, dtype=np.float32), 0.0, 1.0)
    return np.where(v <= 0.0031308, v * 12.92, 1.055 * v ** (1 / 2.4) - 0.055).astype(np.float32)


def luminance(rgb: np.ndarray) -> np.ndarray:
    """Linear relative luminance Y (h, w) of encoded sRGB (h, w, 3) (Rec. 709 weights)."""
    lin = srgb_to_linear(rgb)
    return (0.2126 * lin[..., 0] + 0.7152 * lin[..., 1] + 0.0722 * lin[..., 2]).astype(np.float32)
