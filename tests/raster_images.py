"""Test images made by code (no third-party photos): gradients, a synthetic portrait, text in
PIL's default font, a procedural photo-like scene, a disc. Each returns a PIL image; pixel
values are sRGB-encoded as any image file's are."""

from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw, ImageFilter, ImageFont


def encode(linear: np.ndarray) -> np.ndarray:
    """Linear light [0, 1] → sRGB-encoded uint8."""
    v = np.clip(linear, 0.0, 1.0)
    enc = np.where(v <= 0.0031308, v * 12.92, 1.055 * v ** (1 / 2.4) - 0.055)
    return np.round(enc * 255).astype(np.uint8)


def gradient(w: int = 400, h: int = 100, steps: int | None = None) -> Image.Image:
    """Grey ramp whose *darkness* (1 − linear luminance) grows linearly from 0 at the left to 1 at
    the right; ``steps``: that many flat bands instead of a ramp."""
    x = (np.arange(w) + 0.5) / w
    if steps:
        x = (np.floor(x * steps) + 0.5) / steps
    dark = np.repeat(x[None, :], h, axis=0)
    return Image.fromarray(encode(1.0 - dark), mode="L")


def disc(w: int = 300, h: int = 200, centre=(150.0, 100.0), radius: float = 60.0) -> Image.Image:
    """A black disc on white, anti-aliased by 4x supersampling."""
    s = 4
    yy, xx = np.mgrid[0:h * s, 0:w * s]
    inside = (((xx + 0.5) / s - centre[0]) ** 2 + ((yy + 0.5) / s - centre[1]) ** 2) < radius ** 2
    cover = inside.reshape(h, s, w, s).mean(axis=(1, 3))
    return Image.fromarray(encode(1.0 - cover), mode="L")


def portrait(w: int = 300, h: int = 400) -> Image.Image:
    """A synthetic face: a shaded head (Lambertian ellipsoid lit from the upper left), hair,
    eyes, nose shadow, mouth, on a light vertical background gradient."""
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    u, v = (xx - w / 2) / (0.33 * w), (yy - 0.48 * h) / (0.36 * h)
    bg = 0.75 - 0.25 * yy / h
    r2 = u ** 2 + v ** 2
    head = r2 < 1
    nz = np.sqrt(np.clip(1 - r2, 0, 1))
    light = np.array([-0.5, -0.6, 0.62])
    light /= np.linalg.norm(light)
    shade = np.clip(u * light[0] + v * light[1] + nz * light[2], 0, 1)
    img = np.where(head, 0.08 + 0.62 * shade, bg)
    hair = (r2 < 1.08) & (v < -0.55 + 0.15 * np.abs(u))
    img = np.where(hair, 0.03 + 0.04 * (xx % 7 < 2), img)
    for ex in (-0.38, 0.38):
        eye = ((u - ex) / 0.17) ** 2 + ((v + 0.12) / 0.07) ** 2 < 1
        img = np.where(eye, 0.85, img)
        pupil = ((u - ex) / 0.06) ** 2 + ((v + 0.12) / 0.06) ** 2 < 1
        img = np.where(pupil, 0.02, img)
    nose = (np.abs(u - 0.05) < 0.06 * (v + 0.1) / 0.3) & (v > -0.1) & (v < 0.2)
    img = np.where(nose, img * 0.55, img)
    mouth = (u / 0.3) ** 2 + ((v - 0.45) / 0.06) ** 2 < 1
    img = np.where(mouth, 0.12, img)
    pil = Image.fromarray(encode(img), mode="L")
    return pil.filter(ImageFilter.GaussianBlur(1.0))


def text(w: int = 480, h: int = 160, words: str = "ssk draws") -> Image.Image:
    """Black text in PIL's default font on white."""
    image = Image.new("L", (w, h), 255)
    draw = ImageDraw.Draw(image)
    try:
        font = ImageFont.load_default(size=int(h * 0.45))
    except TypeError:  # Pillow without FreeType's scalable default font
        font = ImageFont.load_default()
    draw.text((w * 0.06, h * 0.2), words, fill=0, font=font)
    return image


def scene(w: int = 480, h: int = 320, seed: int = 3) -> Image.Image:
    """A procedural landscape photo (RGB): sky gradient with a sun, fractal-noise mountains in two
    ranges with height shading, a green meadow with texture, a dark tree."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    t = yy / h
    sky = np.stack([0.25 + 0.5 * t, 0.45 + 0.4 * t, 0.85 + 0.1 * t], axis=-1)
    sun = ((xx - 0.75 * w) ** 2 + (yy - 0.22 * h) ** 2) < (0.07 * h) ** 2
    sky[sun] = (1.0, 0.92, 0.6)

    def ridge(base, amp, octaves=6):
        x = np.arange(w) / w
        y = np.full(w, base)
        for o in range(octaves):
            f = 2 ** o
            phase = rng.random() * 2 * np.pi
            y += amp / f * np.sin(2 * np.pi * f * x * 1.7 + phase) * (0.6 + 0.4 * rng.random())
        return y * h

    img = sky
    for base, amp, colour in ((0.45, 0.12, (0.35, 0.38, 0.5)), (0.6, 0.08, (0.2, 0.28, 0.22))):
        top = ridge(base, amp)
        below = yy > top[None, :]
        depth = np.clip((yy - top[None, :]) / (0.3 * h), 0, 1)[..., None]
        img = np.where(below[..., None], np.array(colour) * (1.0 - 0.5 * depth), img)
    meadow = yy > 0.75 * h + 0.03 * h * np.sin(xx / w * 5)
    grass = 0.5 + 0.2 * rng.random((h, w))
    img = np.where(meadow[..., None], np.stack([0.25 * grass, 0.55 * grass, 0.15 * grass], -1), img)
    trunk = (np.abs(xx - 0.2 * w) < 0.015 * w) & (yy > 0.5 * h) & (yy < 0.85 * h)
    crown = ((xx - 0.2 * w) / (0.09 * w)) ** 2 + ((yy - 0.48 * h) / (0.14 * h)) ** 2 < 1
    img = np.where(trunk[..., None], (0.25, 0.15, 0.08), img)
    img = np.where(crown[..., None], (0.05, 0.22, 0.07), img)
    return Image.fromarray(encode(img), mode="RGB").filter(ImageFilter.GaussianBlur(0.7))


def png_bytes(image: Image.Image, **options) -> bytes:
    import io

    buf = io.BytesIO()
    image.save(buf, format=options.pop("format", "PNG"), **options)
    return buf.getvalue()
