"""Simulated perception: the robot's head camera, rendering, and detection of labelled objects.

A :class:`Camera` (eye, look-at target, intrinsics) renders RGB, depth and a segmentation
mask with PyBullet's CPU renderer (``ER_TINY_RENDERER``; no GPU needed). The depth buffer
is linearised to metres along the optical axis. An object is detected only where its own
pixels are visible in the segmentation — a closed door hides what is behind it — and its
position comes from those pixels alone, back-projected to 3-D.

The detector
    It stands for a trained instance detector that works perfectly when it works:
    the *identity* of an object (its instance name, ``milk-1``) and its class come from
    the segmentation mask, so a detection is never of the wrong object or class, and
    there are no false detections (nothing is reported that is not there). What it can
    get wrong is the position (the noise model below) and whether it reports an object
    at all: too few pixels or too small a visible share is not detected, and the
    kitchen's ``miss=P`` fault (:mod:`sim.faults`) drops each detected object with
    probability P per look. The kitchen also reports the doors and drawers in view with
    their state (one is in view when its handle, closed or where it is now, is in sight).

Centre estimate (the near-surface correction)
    The camera sees an object's surface, which is nearer than its centre. The detector
    knows each object's shape model (a box or an upright cylinder with known half-extents)
    and its orientation, as a model-based pose estimator would; its *position* comes from
    the pixels only. For a convex model the centroid of the visible surface, weighted by
    projected area as pixels weight it, lies at ``centre + offset(ray)`` where ``offset``
    averages the visible faces' centres: each face i facing the camera (normal nᵢ,
    distance hᵢ from the centre, area Aᵢ) weighs Aᵢ·|nᵢ·ray|; the side of a cylinder of
    radius r contributes its visible half, whose area-weighted centroid lies r·π/4 towards
    the camera. The estimate is ``centroid − offset``.

Noise model
    Distances d (m) are from the eye to the visible centroid. In the camera's ray frame
    (two axes across the ray, one along it) the sensor noise has standard deviations
    ``σ_across = lateral[0] + lateral[1]·d`` and ``σ_along = axial[0] + axial[1]·d²`` (a
    depth camera's error grows with the square of range), both scaled by
    ``√max(1, reference_pixels / n)`` when only n pixels are seen. A draw from this
    Gaussian (numpy Generator passed in) is added to the estimate. The reported
    covariance is that sensor covariance plus an isotropic ``model_sigma²`` (pixel
    discretisation, model mismatch) plus, when part of the object is hidden by something
    in front or by the image border (n below the pixels its model predicts at that
    range), an isotropic ``((1 − f)·r_max)²`` with f the visible fraction and r_max its
    largest half-extent: the centroid of a partly hidden object shifts by up to that much.
    An object less than ``min_visible`` visible, or seen in fewer than ``min_pixels``
    pixels, is not detected. Defaults (:class:`NoiseModel`): σ_across = 1 mm + 2 mm/m,
    σ_along = 2 mm + 1.5 mm/m², model_sigma 6 mm, reference 80 px, at least 12 px and
    15 % visible. At 2 m a fully visible object's σ is about 8 mm along the ray.

Speed
    A 320×240 frame renders in a few tens of milliseconds on one CPU core (the renderer
    is fill-bound: large surfaces near the camera cost most); bodies ``hidden`` (see
    :func:`render`) cost nothing; detection takes about 2 ms.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from groundsym.errors import SettingsError
from groundsym.files import atomic_output
from groundsym.gaussian import frozen_array
from groundsym.observation import Observation
from groundsym.world import Perception, View

#: Shapes a target's model may have.
SHAPES = ("box", "cylinder")


@dataclass(frozen=True, slots=True)
class CameraSettings:
    """Intrinsics of the head camera: image size (px), vertical field of view (deg), clip (m)."""

    width: int = 320
    height: int = 240
    fov: float = 60.0
    near: float = 0.05
    far: float = 6.0

    def __post_init__(self) -> None:
        if self.width < 8 or self.height < 8:
            raise SettingsError(
                f"image must be at least 8×8 pixels, got {self.width}×{self.height}"
            )
        if not 1.0 <= self.fov <= 170.0:
            raise SettingsError(f"fov must be between 1 and 170 degrees, got {self.fov}")
        if not 0.0 < self.near < self.far:
            raise SettingsError(f"need 0 < near < far, got near={self.near}, far={self.far}")

    @property
    def aspect(self) -> float:
        """Return width / height."""
        return self.width / self.height

    def projection_matrix(self) -> NDArray[np.float64]:
        """Return the 4×4 OpenGL perspective matrix (camera → clip), acting on column vectors."""
        f = 1.0 / math.tan(math.radians(self.fov) / 2.0)
        n, fa = self.near, self.far
        return np.array(
            [
                [f / self.aspect, 0.0, 0.0, 0.0],
                [0.0, f, 0.0, 0.0],
                [0.0, 0.0, (fa + n) / (n - fa), 2.0 * fa * n / (n - fa)],
                [0.0, 0.0, -1.0, 0.0],
            ]
        )


@dataclass(frozen=True, slots=True)
class HeadMount:
    """Where the head camera sits on the mobile base, in the base frame (m; x forward, z up).

    The default eye is just in front of the head on the robot's mast (sim.robot).

    With no look-at target the camera looks ``look_ahead`` m ahead of the base, at
    ``look_height`` m above the floor.
    """

    forward: float = -0.04
    lateral: float = 0.0
    height: float = 1.5
    look_ahead: float = 1.0
    look_height: float = 0.8


@dataclass(frozen=True, slots=True, eq=False)
class Camera:
    """A pinhole camera at ``eye`` looking at ``target`` (world frame, m), with intrinsics."""

    eye: NDArray[np.float64]
    target: NDArray[np.float64]
    settings: CameraSettings = field(default_factory=CameraSettings)
    up: NDArray[np.float64] = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))

    def __post_init__(self) -> None:
        object.__setattr__(self, "eye", frozen_array(self.eye, (3,), "eye"))
        object.__setattr__(self, "target", frozen_array(self.target, (3,), "target"))
        object.__setattr__(self, "up", frozen_array(self.up, (3,), "up"))
        forward = self.target - self.eye
        if np.linalg.norm(forward) < 1e-6:
            raise ValueError("camera target must differ from its eye")
        if np.linalg.norm(np.cross(forward, self.up)) < 1e-6 * np.linalg.norm(forward):
            raise ValueError("camera up vector must not be parallel to the viewing direction")

    def view_matrix(self) -> NDArray[np.float64]:
        """Return the 4×4 OpenGL look-at matrix (world → camera; the camera looks down −z)."""
        f = self.target - self.eye
        f = f / np.linalg.norm(f)
        s = np.cross(f, self.up)
        s = s / np.linalg.norm(s)
        u = np.cross(s, f)
        view = np.eye(4)
        view[0, :3], view[1, :3], view[2, :3] = s, u, -f
        view[:3, 3] = -view[:3, :3] @ self.eye
        return view

    def projection_matrix(self) -> NDArray[np.float64]:
        """Return the 4×4 OpenGL projection matrix of this camera's intrinsics."""
        return self.settings.projection_matrix()


def camera_pose_for(
    base_position: ArrayLike,
    yaw: float,
    target: ArrayLike | None = None,
    mount: HeadMount | None = None,
    settings: CameraSettings | None = None,
) -> Camera:
    """Return the head camera of a base at base_position (3,) with yaw (rad), looking at target.

    Without a target the camera looks straight ahead and down (see :class:`HeadMount`).
    """
    mount = mount or HeadMount()
    base = np.asarray(base_position, dtype=np.float64)
    heading = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    left = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
    eye = np.array(
        [*(base[:2] + mount.forward * heading[:2] + mount.lateral * left[:2]), mount.height]
    )
    if target is None:
        look = np.array([*(base[:2] + mount.look_ahead * heading[:2]), mount.look_height])
    else:
        look = np.asarray(target, dtype=np.float64)
    direction = look - eye
    # Looking (almost) straight down: the image's up is the base heading instead of z.
    horizontal = float(np.linalg.norm(direction[:2]))
    up = np.array([0.0, 0.0, 1.0]) if horizontal > 1e-3 * np.linalg.norm(direction) else heading
    return Camera(eye, look, settings or CameraSettings(), up)


@dataclass(frozen=True, slots=True, eq=False)
class Frame:
    """One rendered image: RGB (h, w, 3) uint8, metric depth (h, w) m, segmentation (h, w).

    ``segmentation`` holds the PyBullet body id seen at each pixel (−1 for nothing).
    """

    camera: Camera
    rgb: NDArray[np.uint8]
    depth: NDArray[np.float64]
    segmentation: NDArray[np.int32]

    def view(self) -> View:
        """Return the :class:`groundsym.world.View` of this frame (for what was in sight)."""
        return View(self.camera.view_matrix(), self.camera.projection_matrix(), self.depth)


def linearise_depth(buffer: NDArray[np.float64], near: float, far: float) -> NDArray[np.float64]:
    """Return the metric depth (m along the optical axis) of an OpenGL depth buffer in [0, 1]."""
    return far * near / (far - (far - near) * buffer)


def render(client: int, camera: Camera, hidden: Iterable[int] = ()) -> Frame:
    """Return the RGB, metric depth and segmentation the camera sees in the physics client.

    Bodies in ``hidden`` are left out of the image (made transparent for the one frame
    and restored): the robot holding its arm out of its camera's view while it looks.
    The CPU renderer skips them entirely, which also saves the time of drawing them.
    A link whose visual shapes have different colours stays drawn (PyBullet could not
    restore its colours exactly).
    """
    import pybullet as p

    s = camera.settings
    colours: dict[tuple[int, int], set[tuple[float, ...]]] = {}
    for body in hidden:
        for data in p.getVisualShapeData(body, physicsClientId=client):
            colours.setdefault((body, data[1]), set()).add(tuple(data[7]))
    # PyBullet recolours all shapes of a link at once: a link of several colours could
    # not be restored exactly, so it stays drawn.
    saved = [(body, link, next(iter(c))) for (body, link), c in colours.items() if len(c) == 1]
    try:
        for body, link, rgba in saved:
            p.changeVisualShape(body, link, rgbaColor=[*rgba[:3], 0.0], physicsClientId=client)
        _, _, rgba, depth_buffer, seg = p.getCameraImage(
            s.width,
            s.height,
            viewMatrix=camera.view_matrix().T.reshape(-1).tolist(),
            projectionMatrix=camera.projection_matrix().T.reshape(-1).tolist(),
            renderer=p.ER_TINY_RENDERER,
            shadow=0,
            physicsClientId=client,
        )
    finally:
        for body, link, colour in saved:
            p.changeVisualShape(body, link, rgbaColor=colour, physicsClientId=client)
    rgb = np.asarray(rgba, dtype=np.uint8).reshape(s.height, s.width, 4)[:, :, :3].copy()
    buffer = np.asarray(depth_buffer, dtype=np.float64).reshape(s.height, s.width)
    depth = linearise_depth(buffer, s.near, s.far)
    segmentation = np.asarray(seg, dtype=np.int32).reshape(s.height, s.width).copy()
    for array in (rgb, depth, segmentation):
        array.setflags(write=False)
    return Frame(camera, rgb, depth, segmentation)


@dataclass(frozen=True, slots=True, eq=False)
class Target:
    """An object the detector knows: body id, instance name, class label, shape model.

    ``half_extents`` (3,) are in the body frame (m): a box's half sizes, or for an upright
    ``cylinder`` (axis = body z) its radius, radius, half-height.
    """

    body: int
    name: str
    label: str
    half_extents: NDArray[np.float64]
    shape: str = "box"

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "half_extents", frozen_array(self.half_extents, (3,), "half_extents")
        )
        if self.shape not in SHAPES:
            raise ValueError(f"shape must be one of {', '.join(SHAPES)}, got {self.shape!r}")
        if np.any(self.half_extents <= 0):
            raise ValueError(f"half_extents must be positive, got {self.half_extents.tolist()}")
        if not self.label:
            raise ValueError("a target needs a class label")

    @classmethod
    def of_class(cls, body: int, name: str, label: str, shape: str, size: ArrayLike) -> Target:
        """Return the target of a body whose class has shape and full size (3,) in m.

        size is (x, y, z) extents for a box, (diameter, diameter, height) for a cylinder,
        as :class:`sim.objects.ObjectClass` gives them.
        """
        return cls(body, name, label, np.asarray(size, dtype=np.float64) / 2.0, shape)


@dataclass(frozen=True, slots=True)
class NoiseModel:
    """The detector's noise model (see the module docstring); metres, metres per metre."""

    lateral: tuple[float, float] = (0.001, 0.002)
    axial: tuple[float, float] = (0.002, 0.0015)
    model_sigma: float = 0.006
    reference_pixels: int = 80
    min_pixels: int = 12
    min_visible: float = 0.15

    def __post_init__(self) -> None:
        if min(*self.lateral, *self.axial) < 0 or self.model_sigma <= 0:
            raise ValueError("noise standard deviations must be non-negative (model_sigma > 0)")
        if self.reference_pixels < 1 or self.min_pixels < 1:
            raise ValueError("pixel counts must be at least 1")
        if not 0.0 <= self.min_visible <= 1.0:
            raise ValueError(f"min_visible must be a fraction in [0, 1], got {self.min_visible}")

    def sensor_sigmas(self, distance: float, pixels: int) -> tuple[float, float]:
        """Return (σ across the ray, σ along the ray) in m at distance (m) from n pixels."""
        scale = math.sqrt(max(1.0, self.reference_pixels / max(pixels, 1)))
        across = self.lateral[0] + self.lateral[1] * distance
        along = self.axial[0] + self.axial[1] * distance**2
        return across * scale, along * scale


def ray_frame(ray: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return a 3×3 rotation whose columns are two unit axes across ray and ray itself."""
    along = ray / np.linalg.norm(ray)
    helper = np.array([0.0, 0.0, 1.0]) if abs(along[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    first = np.cross(along, helper)
    first /= np.linalg.norm(first)
    second = np.cross(along, first)
    return np.column_stack([first, second, along])


def surface_offset(
    target: Target, rotation: NDArray[np.float64], ray: NDArray[np.float64]
) -> tuple[NDArray[np.float64], float]:
    """Return (offset of the visible-surface centroid from the centre (3,), projected area m²).

    rotation is the body's 3×3 orientation, ray the unit viewing direction (camera → object).
    """
    h = target.half_extents
    offset = np.zeros(3)
    total = 0.0
    if target.shape == "box":
        for axis in range(3):
            normal = rotation[:, axis]
            facing = -float(normal @ ray)
            other = [i for i in range(3) if i != axis]
            area = 4.0 * h[other[0]] * h[other[1]]
            sign = 1.0 if facing > 0 else -1.0
            weight = area * abs(facing)
            offset += weight * sign * h[axis] * normal
            total += weight
    else:
        radius, half_height = max(h[0], h[1]), h[2]
        up = rotation[:, 2]
        facing = -float(up @ ray)
        weight = math.pi * radius**2 * abs(facing)
        offset += weight * (1.0 if facing > 0 else -1.0) * half_height * up
        total += weight
        across = ray - (ray @ up) * up
        norm = float(np.linalg.norm(across))
        if norm > 1e-9:
            weight = 4.0 * radius * half_height * norm
            offset += weight * (-math.pi / 4.0 * radius) * across / norm
            total += weight
    return offset / total, total


def pixel_rays(camera: Camera) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return per-pixel (x, y) factors: camera-frame x = fx·depth, y = fy·depth, each (h, w)."""
    s = camera.settings
    projection = camera.projection_matrix()
    # TinyRenderer samples pixel (col, row) at integer coordinates counted from the bottom
    # left, and returns the rows top first; measured: half-pixel centres bias by half a pixel.
    cols = np.arange(s.width) / s.width * 2.0 - 1.0
    rows = 1.0 - (np.arange(s.height) + 1.0) / s.height * 2.0
    fx = np.broadcast_to(cols[None, :] / projection[0, 0], (s.height, s.width))
    fy = np.broadcast_to(rows[:, None] / projection[1, 1], (s.height, s.width))
    return fx, fy


@dataclass(frozen=True, slots=True, eq=False)
class Detection:
    """One detected target: its ``seen`` observation, pixel count and visible fraction (0–1)."""

    target: Target
    observation: Observation
    pixels: int
    visible: float


def detections(
    client: int,
    frame: Frame,
    targets: Iterable[Target],
    rng: np.random.Generator,
    noise: NoiseModel | None = None,
    *,
    time: float | None = None,
    task: str | None = None,
) -> tuple[Detection, ...]:
    """Return the detection of every target with enough visible pixels in frame.

    Targets are handled in the order given (so noise draws are reproducible from rng);
    the client is asked only for each visible target's orientation (its shape model's).
    """
    import pybullet as p

    noise = noise or NoiseModel()
    seg = frame.segmentation.reshape(-1)
    present = set(np.unique(seg).tolist())
    camera = frame.camera
    settings = camera.settings
    inverse_view = np.linalg.inv(camera.view_matrix())
    fx, fy = pixel_rays(camera)
    fx_flat, fy_flat = fx.reshape(-1), fy.reshape(-1)
    depth = frame.depth.reshape(-1)
    # Size of a pixel per metre of depth (square pixels).
    pixel_per_metre = 2.0 * math.tan(math.radians(settings.fov) / 2.0) / settings.height
    found: list[Detection] = []
    for target in targets:
        if target.body not in present:
            continue
        index = np.flatnonzero(seg == target.body)
        n = int(index.size)
        if n < noise.min_pixels:
            continue
        z = depth[index]
        cam = np.column_stack([fx_flat[index] * z, fy_flat[index] * z, -z, np.ones(n)])
        points = (cam @ inverse_view.T)[:, :3]
        # A pixel covers projected area ∝ range²: weighting by it gives the area-weighted
        # centroid that the shape model predicts, even at close range.
        weights = z**2 * (1.0 + fx_flat[index] ** 2 + fy_flat[index] ** 2)
        centroid = weights @ points / float(np.sum(weights))
        ray = centroid - camera.eye
        distance = float(np.linalg.norm(ray))
        ray /= distance
        _, orientation = p.getBasePositionAndOrientation(target.body, physicsClientId=client)
        rotation = np.asarray(p.getMatrixFromQuaternion(orientation)).reshape(3, 3)
        offset, area = surface_offset(target, rotation, ray)
        expected = area / (pixel_per_metre * float(np.mean(z))) ** 2
        visible = min(1.0, n / expected) if expected > 0 else 1.0
        if visible < noise.min_visible:
            continue
        across, along = noise.sensor_sigmas(distance, n)
        axes = ray_frame(ray)
        sensor = axes @ np.diag([across**2, across**2, along**2]) @ axes.T
        hidden = (1.0 - visible) * float(np.max(target.half_extents))
        cov = sensor + np.eye(3) * (noise.model_sigma**2 + hidden**2)
        draw = axes @ (rng.standard_normal(3) * np.array([across, across, along]))
        observation = Observation(
            target.label,
            centroid - offset + draw,
            0.5 * (cov + cov.T),
            "seen",
            task,
            time,
            target.name,
        )
        found.append(Detection(target, observation, n, visible))
    return tuple(found)


def detect(
    client: int,
    frame: Frame,
    targets: Iterable[Target],
    rng: np.random.Generator,
    noise: NoiseModel | None = None,
    *,
    time: float | None = None,
    task: str | None = None,
) -> tuple[Observation, ...]:
    """Return a ``seen`` observation of every target detected in frame (see detections)."""
    found = detections(client, frame, targets, rng, noise, time=time, task=task)
    return tuple(d.observation for d in found)


def perceive(
    client: int,
    cameras: Camera | Sequence[Camera],
    targets: Iterable[Target],
    rng: np.random.Generator,
    noise: NoiseModel | None = None,
    *,
    time: float | None = None,
    task: str | None = None,
    hidden: Iterable[int] = (),
) -> Perception:
    """Return what the camera(s) see: ``seen`` observations and the views they came from.

    ``hidden`` bodies (the robot, what it holds) are left out of the images (see render).
    """
    views: list[View] = []
    observations: list[Observation] = []
    known = tuple(targets)
    left_out = tuple(hidden)
    for camera in [cameras] if isinstance(cameras, Camera) else list(cameras):
        frame = render(client, camera, left_out)
        views.append(frame.view())
        observations.extend(detect(client, frame, known, rng, noise, time=time, task=task))
    return Perception(tuple(observations), tuple(views))


def save_png(frame: Frame, path: str, what: str = "rgb") -> None:
    """Write the frame's rgb, depth or segmentation image to a PNG file (atomically)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    image: Any
    if what == "rgb":
        image, cmap = frame.rgb, None
    elif what == "depth":
        image, cmap = frame.depth, "viridis"
    elif what == "segmentation":
        image, cmap = frame.segmentation % 20, "tab20"
    else:
        raise ValueError(f"what must be rgb, depth or segmentation, got {what!r}")
    with atomic_output(path, suffix=".png") as temporary:
        plt.imsave(temporary, image, cmap=cmap)
