"""Pictures of the kitchen: an overview from the room's open side, and episode key frames.

Images are rendered with PyBullet's CPU renderer (no GPU needed) and written as PNG by a
small writer here (zlib, no extra dependency), atomically: a temporary file in the same
directory, then a rename, so a failed render leaves no partial picture.
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from groundsym.errors import InputError
from groundsym.files import write_bytes_atomic
from sim.bullet import p
from sim.scene import Scene


class Scenery(Protocol):
    """What a picture needs of a kitchen: its physics client, its scene and its clock."""

    @property
    def client(self) -> int:
        """Return the physics client id."""
        ...

    @property
    def scene(self) -> Scene:
        """Return the scene the kitchen was built from."""
        ...

    def time(self) -> float:
        """Return simulated seconds."""
        ...


@dataclass(frozen=True, slots=True)
class View:
    """A render camera: eye and target (m, world frame), vertical field of view (deg), size."""

    eye: tuple[float, float, float]
    target: tuple[float, float, float]
    fov: float = 62.0
    width: int = 1024
    height: int = 640

    def __post_init__(self) -> None:
        if not (16 <= self.width <= 4096 and 16 <= self.height <= 4096):
            raise ValueError(
                f"image size must be 16–4096 pixels a side, got {self.width}×{self.height}"
            )
        if not 10.0 <= self.fov <= 120.0:
            raise ValueError(f"fov must be 10–120 degrees, got {self.fov}")


def overview(kitchen: Scenery, width: int = 1024, height: int = 640) -> View:
    """Return a camera high in the room's open side that sees every piece of furniture."""
    x0, y0, x1, y1 = kitchen.scene.room
    cx = (x0 + x1) / 2
    depth = y1 - y0
    fov = 60.0
    # From just outside the open side, high enough to see over the robot at the table.
    eye = (cx, y0 - 0.7, 3.1)
    target = (cx, y1 - 0.5 * depth, 0.45)
    return View(eye, target, fov, width, height)


def view_of(
    kitchen: Scenery,
    point: tuple[float, float, float],
    width: int = 640,
    height: int = 480,
    distance: float = 1.4,
) -> View:
    """Return a camera looking at point from distance m towards the room's middle, 0.6 m up."""
    x0, y0, x1, y1 = kitchen.scene.room
    middle = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
    at = np.asarray(point[:2], dtype=np.float64)
    towards = middle - at
    length = float(np.linalg.norm(towards))
    step = towards / length if length > 1e-6 else np.array([0.0, -1.0])
    eye = at + distance * step
    return View(
        (float(eye[0]), float(eye[1]), float(point[2]) + 0.6),
        (float(point[0]), float(point[1]), float(point[2])),
        55.0,
        width,
        height,
    )


def render_rgb(kitchen: Scenery, view: View) -> NDArray[np.uint8]:
    """Return the (h, w, 3) RGB image the view sees in the kitchen."""
    c = kitchen.client
    matrix = p.computeViewMatrix(view.eye, view.target, [0, 0, 1], physicsClientId=c)
    projection = p.computeProjectionMatrixFOV(
        view.fov, view.width / view.height, 0.05, 20.0, physicsClientId=c
    )
    _, _, rgba, _, _ = p.getCameraImage(
        view.width,
        view.height,
        viewMatrix=matrix,
        projectionMatrix=projection,
        renderer=p.ER_TINY_RENDERER,
        lightDirection=[0.4, -0.6, 1.0],
        lightColor=[1.0, 1.0, 0.97],
        lightAmbientCoeff=0.55,
        lightDiffuseCoeff=0.5,
        lightSpecularCoeff=0.05,
        shadow=1,
        physicsClientId=c,
    )
    image = np.asarray(rgba, dtype=np.uint8).reshape(view.height, view.width, 4)
    return image[:, :, :3].copy()


def png_bytes(image: NDArray[np.uint8]) -> bytes:
    """Return the PNG encoding of an (h, w, 3) uint8 RGB image."""
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        raise ValueError(f"expected an (h, w, 3) uint8 image, got {image.shape} {image.dtype}")
    h, w, _ = image.shape
    rows = np.concatenate([np.zeros((h, 1), dtype=np.uint8), image.reshape(h, w * 3)], axis=1)

    def chunk(kind: bytes, data: bytes) -> bytes:
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    header = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(rows.tobytes(), 6))
        + chunk(b"IEND", b"")
    )


def write_png(image: NDArray[np.uint8], path: str | Path) -> Path:
    """Write image to path atomically and return the path."""
    target = Path(path)
    directory = target.parent if str(target.parent) else Path(".")
    if not directory.is_dir():
        raise InputError(
            f"cannot write {str(target)!r}: directory {str(directory)!r} does not exist; "
            "create it or choose another output path"
        )
    write_bytes_atomic(target, png_bytes(image))
    return target


def render_kitchen(
    kitchen: Scenery, path: str | Path, width: int = 1024, height: int = 640
) -> Path:
    """Render the kitchen's overview to a PNG file and return its path."""
    return write_png(render_rgb(kitchen, overview(kitchen, width, height)), path)


class KeyFrames:
    """Writes numbered overview frames of an episode into a directory (frame-000.png, ...)."""

    def __init__(self, kitchen: Scenery, directory: str | Path, width: int = 640) -> None:
        self.kitchen = kitchen
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.view = overview(kitchen, width, int(width * 0.625))
        self.count = 0

    def capture(self, caption: str = "") -> Path:
        """Render one frame now and return its path (caption goes into an index file)."""
        path = self.directory / f"frame-{self.count:03d}.png"
        write_png(render_rgb(self.kitchen, self.view), path)
        with (self.directory / "frames.txt").open("a", encoding="utf-8") as index:
            index.write(f"{path.name}\t{self.kitchen.time():.2f}\t{caption}\n")
        self.count += 1
        return path
