"""Raster decoding: hostile and unusual images (truncated, huge, palette, 16-bit, alpha, EXIF
rotation, blank), each against what the pixels must be."""

from __future__ import annotations

import io
import struct
import time
import zlib

import numpy as np
import pytest
from PIL import Image

from ssk_cli.drawing.load import read_drawing
from ssk_cli.drawing.raster import read_raster
from ssk_cli.drawing.raster.decode import decode, is_raster
from ssk_cli.errors import EmptyInputError, InputError, UsageError
from tests import raster_images as R


def png_header_only(width: int, height: int) -> bytes:
    """A PNG whose IHDR claims width x height (8-bit grey) with one tiny IDAT: a decompression
    bomb's header without its body."""
    def chunk(kind: bytes, body: bytes) -> bytes:
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"\0" * 64)) + chunk(b"IEND", b"")


def test_truncated_image_is_one_clear_error():
    data = R.png_bytes(R.portrait(150, 200))
    with pytest.raises(InputError, match="truncated or damaged"):
        decode("face.png", data[: len(data) // 2])
    jpeg = R.png_bytes(R.scene(), format="JPEG", quality=90)
    with pytest.raises(InputError, match="truncated or damaged"):
        decode("scene.jpg", jpeg[: len(jpeg) // 3])


def test_a_20k_by_20k_image_is_refused_from_its_header():
    data = png_header_only(20000, 20000)
    started = time.perf_counter()
    with pytest.raises(UsageError, match="--max-pixels") as err:
        decode("bomb.png", data)
    assert time.perf_counter() - started < 1.0
    assert "20000 x 20000" in str(err.value) or "too many pixels" in str(err.value)


def test_max_pixels_names_the_cap_and_raising_it_reads_the_image():
    data = R.png_bytes(R.gradient(100, 100))
    with pytest.raises(UsageError, match="10,000 pixels, over the cap of 5,000"):
        decode("g.png", data, max_pixels=5000)
    assert decode("g.png", data, max_pixels=10_000).shape == (100, 100)
    before = Image.MAX_IMAGE_PIXELS
    with pytest.raises(UsageError):
        decode("bomb.png", png_header_only(20000, 20000), max_pixels=1000)
    assert Image.MAX_IMAGE_PIXELS == before            # Pillow's own guard is put back


def test_palette_image_with_transparency():
    rgb = np.zeros((20, 30, 3), np.uint8)
    rgb[:, :10] = (200, 30, 30)
    rgb[:, 10:20] = (30, 30, 200)
    rgb[:, 20:] = (0, 0, 0)
    image = Image.fromarray(rgb).convert("P", palette=Image.Palette.ADAPTIVE, colors=4)
    black = image.getpixel((25, 5))
    image.info["transparency"] = black
    data = R.png_bytes(image, transparency=black)
    pic = decode("p.png", data)
    assert pic.mode == "P"
    assert np.allclose(pic.rgb[5, 5], np.array([200, 30, 30]) / 255, atol=2 / 255)
    assert np.allclose(pic.rgb[5, 25], 1.0)          # the transparent index shows white paper


def test_16_bit_grey():
    ramp = np.tile(np.linspace(0, 65535, 64).astype(np.uint16), (8, 1))
    image = Image.fromarray(ramp)
    buf = io.BytesIO()
    image.save(buf, format="PNG")
    pic = decode("deep.png", buf.getvalue())
    assert np.allclose(pic.rgb[..., 0], ramp / 65535.0, atol=1e-6)
    assert pic.rgb.max() == pytest.approx(1.0) and pic.rgb.min() == 0.0


def test_alpha_is_composited_on_white():
    rgba = np.zeros((10, 30, 4), np.uint8)
    rgba[:, :10] = (0, 0, 0, 255)
    rgba[:, 10:20] = (0, 0, 0, 0)
    rgba[:, 20:] = (0, 0, 0, 128)
    pic = decode("a.png", R.png_bytes(Image.fromarray(rgba, mode="RGBA")))
    assert np.allclose(pic.rgb[:, :10], 0.0)
    assert np.allclose(pic.rgb[:, 10:20], 1.0)
    assert np.allclose(pic.rgb[:, 20:], 1 - 128 / 255, atol=1e-6)
    la = Image.fromarray(rgba[..., [0, 3]], mode="LA")
    assert np.allclose(decode("la.png", R.png_bytes(la)).rgb, pic.rgb)


@pytest.mark.parametrize("fmt", ["JPEG", "PNG", "TIFF"])
def test_exif_orientation_is_respected(fmt):
    """Orientation 6 (the camera held turned right): the picture shows rotated 90° clockwise."""
    arr = np.full((40, 60), 255, np.uint8)
    arr[:, :20] = 0                                    # dark left third as stored
    image = Image.fromarray(arr)
    exif = Image.Exif()
    exif[0x0112] = 6
    data = R.png_bytes(image, format=fmt, exif=exif.tobytes(), **({"quality": 95} if fmt == "JPEG" else {}))
    pic = decode("turned." + fmt.lower(), data)
    want = np.rot90(arr, k=-1) / 255.0                 # clockwise
    assert pic.shape == want.shape == (60, 40)
    assert np.mean(np.abs(pic.rgb[..., 0] - want)) < 0.03


def test_blank_images_say_so():
    for image in (Image.new("L", (50, 40), 255), Image.new("RGBA", (50, 40), (0, 0, 0, 0))):
        with pytest.raises(EmptyInputError, match="blank"):
            read_raster("blank.png", R.png_bytes(image), width=0.2)


def test_not_an_image_and_empty_file():
    with pytest.raises(InputError, match="not a PNG, JPEG or TIFF"):
        decode("x.png", b"hello, not an image")
    with pytest.raises(EmptyInputError, match="empty"):
        decode("x.png", b"")


def test_the_loader_dispatches_by_suffix_and_magic_bytes():
    data = R.png_bytes(R.disc())
    assert is_raster("d.PNG", b"") and is_raster("stdin", data) and not is_raster("d.svg", b"<svg")
    strokes, report = read_drawing("stdin", data, width=0.3, style="contours")
    assert strokes.source == "raster" and "contours" in report.summary()
    assert strokes.width == pytest.approx(0.3)


def test_size_from_the_images_dpi():
    image = R.gradient(300, 100)
    strokes, _ = read_raster("g.png", R.png_bytes(image, dpi=(150, 150)), style="hatch")
    assert strokes.width == pytest.approx(300 / 150 * 0.0254, rel=1e-3)  # PNG stores dots per metre


def test_bad_options():
    data = R.png_bytes(R.disc())
    with pytest.raises(UsageError, match="--style"):
        read_raster("d.png", data, style="crayon")
    with pytest.raises(UsageError, match="--pen-width"):
        read_raster("d.png", data, pen_width=-1.0)
    with pytest.raises(UsageError, match="four pen widths"):
        read_raster("d.png", data, width=0.004)
