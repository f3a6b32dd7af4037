"""Camera model of the marker-tracking set-up (Zhu 2014, section 3).

Each camera records a 2D image whose x and y axes show two phantom axes (signed). A pixel
coordinate ``p`` maps to a phantom coordinate (mm) along the axis its image axis shows by

    X_axis = sign * (p - origin_px) * scale_mm_per_px,

so ``origin_px`` is the pixel where the phantom origin projects. The file also gives the apex
plane (centre and radius) needed by eq. 1.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import cast

import numpy as np

from cardiocal.errors import InputError
from cardiocal.io import read_yaml

AXES = ("x", "y", "z")
_SIGNED_AXIS = {"enum": ["+x", "-x", "+y", "-y", "+z", "-z"]}

CAMERAS_SCHEMA = {
    "type": "object",
    "additionalProperties": False,
    "required": ["cameras", "apex_plane"],
    "properties": {
        "cameras": {
            "type": "object",
            "minProperties": 1,
            "additionalProperties": {
                "type": "object",
                "required": ["scale_mm_per_px", "origin_px", "image_x_axis", "image_y_axis"],
                "additionalProperties": False,
                "properties": {
                    "scale_mm_per_px": {"type": "number", "exclusiveMinimum": 0},
                    "origin_px": {
                        "type": "array",
                        "items": {"type": "number"},
                        "minItems": 2,
                        "maxItems": 2,
                    },
                    "image_x_axis": _SIGNED_AXIS,
                    "image_y_axis": _SIGNED_AXIS,
                },
            },
        },
        "apex_plane": {
            "type": "object",
            "required": ["centre_mm", "radius_mm"],
            "additionalProperties": False,
            "properties": {
                "centre_mm": {
                    "type": "array",
                    "items": {"type": "number"},
                    "minItems": 3,
                    "maxItems": 3,
                },
                "radius_mm": {"type": "number", "exclusiveMinimum": 0},
            },
        },
    },
}


@dataclass(frozen=True)
class Camera:
    """One calibrated camera: which signed phantom axis each image axis shows, and the scale."""

    name: str
    scale_mm_per_px: float
    origin_px: tuple[float, float]
    image_x_axis: str  # e.g. "-z": image x grows as phantom z decreases
    image_y_axis: str

    def axis_of(self, image_axis: int) -> str:
        """Phantom axis name ("x", "y" or "z") shown by image axis 0 (x) or 1 (y)."""
        return (self.image_x_axis, self.image_y_axis)[image_axis][1]

    def pixels_to_mm(self, pixels: np.ndarray, image_axis: int) -> np.ndarray:
        """Phantom coordinate (mm) along the axis shown by ``image_axis``, from
        pixel coordinates."""
        signed = (self.image_x_axis, self.image_y_axis)[image_axis]
        sign = 1.0 if signed[0] == "+" else -1.0
        return (
            sign
            * (np.asarray(pixels, dtype=float) - self.origin_px[image_axis])
            * self.scale_mm_per_px
        )

    def mm_to_pixels(self, position_mm: np.ndarray) -> np.ndarray:
        """Project phantom positions (..., 3) in mm to pixel coordinates (..., 2)
        (the inverse map)."""
        position_mm = np.asarray(position_mm, dtype=float)
        pixels = []
        for image_axis, signed in enumerate((self.image_x_axis, self.image_y_axis)):
            sign = 1.0 if signed[0] == "+" else -1.0
            coordinate = position_mm[..., AXES.index(signed[1])]
            pixels.append(self.origin_px[image_axis] + sign * coordinate / self.scale_mm_per_px)
        return np.stack(pixels, axis=-1)


@dataclass(frozen=True)
class ApexPlane:
    """The circular disk driving the apex: centre O (mm) and radius r (mm) of paper eq. 1.

    The apex marker sits at O + (0, r, 0) in the reference configuration.
    """

    centre_mm: tuple[float, float, float]
    radius_mm: float


@dataclass(frozen=True)
class CameraRig:
    cameras: dict[str, Camera]
    apex_plane: ApexPlane
    path: Path | None = None

    def cameras_showing(self, axis: str) -> list[Camera]:
        """Cameras one of whose image axes shows phantom ``axis``."""
        return [c for c in self.cameras.values() if axis in (c.axis_of(0), c.axis_of(1))]


def read_cameras(path: str | Path) -> CameraRig:
    """Read and validate ``cameras.yaml`` (format in data/raw/README.md)."""
    document = read_yaml(path, CAMERAS_SCHEMA)
    cameras = {}
    for name, entry in document["cameras"].items():
        camera = Camera(
            name=str(name),
            scale_mm_per_px=float(entry["scale_mm_per_px"]),
            origin_px=(float(entry["origin_px"][0]), float(entry["origin_px"][1])),
            image_x_axis=entry["image_x_axis"],
            image_y_axis=entry["image_y_axis"],
        )
        if camera.axis_of(0) == camera.axis_of(1):
            raise InputError(
                path, f"cameras/{name}", "image_x_axis and image_y_axis show the same phantom axis"
            )
        cameras[camera.name] = camera
    plane = document["apex_plane"]
    apex_plane = ApexPlane(
        cast(tuple[float, float, float], tuple(float(c) for c in plane["centre_mm"])),
        float(plane["radius_mm"]),
    )
    return CameraRig(cameras=cameras, apex_plane=apex_plane, path=Path(path))
