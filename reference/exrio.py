"""Read and write float32 EXR files with named channels through mi.Bitmap."""

from __future__ import annotations

import numpy as np


def _mi():
    import mitsuba as mi

    if mi.variant() is None:
        mi.set_variant("scalar_rgb")
    return mi


def write_exr(path, channels: dict) -> None:
    """Write {name: (H, W) array} as a float32 multi-channel EXR (OpenEXR sorts the names)."""
    mi = _mi()
    names = list(channels)
    data = np.stack([np.asarray(channels[n], dtype=np.float32) for n in names], axis=-1)
    bmp = mi.Bitmap(np.ascontiguousarray(data), pixel_format=mi.Bitmap.PixelFormat.MultiChannel,
                    channel_names=names)
    bmp.write(str(path))


def read_exr(path) -> dict:
    """Read an EXR into {name: (H, W) float32 array}."""
    mi = _mi()
    bmp = mi.Bitmap(str(path))
    names = [f.name for f in bmp.struct_()]
    data = np.array(bmp, copy=True)
    if data.ndim == 2:
        data = data[..., None]
    return {n: data[..., k] for k, n in enumerate(names)}
