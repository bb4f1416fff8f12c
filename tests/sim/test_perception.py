"""Perception: camera geometry, metric depth, detection accuracy, occlusion, determinism."""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import pytest

from sim.perception import (
    Camera,
    CameraSettings,
    NoiseModel,
    Target,
    camera_pose_for,
    detect,
    detections,
    linearise_depth,
    perceive,
    render,
    save_png,
    surface_offset,
)

p = pytest.importorskip("pybullet")

#: 99.9 % quantile of the χ² distribution with 3 degrees of freedom.
CHI2_3_999 = 16.266
TABLE_TOP = 0.74
FRIDGE_HALF = (0.3, 0.3, 0.5)
FRIDGE_CENTRE = (2.0, 0.0)
WALL = 0.02
Colour = tuple[float, float, float, float]
Vec = tuple[float, float, float]


def make_box(client: int, half: Vec, position: Vec, rgba: Colour, yaw: float = 0.0) -> int:
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=rgba, physicsClientId=client)
    orientation = p.getQuaternionFromEuler((0.0, 0.0, yaw))
    return int(p.createMultiBody(0.0, col, vis, position, orientation, physicsClientId=client))


def make_cylinder(client: int, radius: float, height: float, position: Vec, rgba: Colour) -> int:
    col = p.createCollisionShape(
        p.GEOM_CYLINDER, radius=radius, height=height, physicsClientId=client
    )
    vis = p.createVisualShape(
        p.GEOM_CYLINDER, radius=radius, length=height, rgbaColor=rgba, physicsClientId=client
    )
    return int(p.createMultiBody(0.0, col, vis, position, physicsClientId=client))


def make_fridge(client: int) -> int:
    """A cabinet open at −x with a middle shelf and a door hinged at its front −y edge."""
    hx, hy, hz = FRIDGE_HALF
    walls = [
        ((hx, hy, WALL), (0.0, 0.0, hz - WALL)),
        ((hx, hy, WALL), (0.0, 0.0, -hz + WALL)),
        ((WALL, hy, hz), (hx - WALL, 0.0, 0.0)),
        ((hx, WALL, hz), (0.0, hy - WALL, 0.0)),
        ((hx, WALL, hz), (0.0, -hy + WALL, 0.0)),
        ((hx - WALL, hy - WALL, WALL / 2), (0.0, 0.0, 0.0)),
    ]
    white = (0.9, 0.9, 0.92, 1.0)
    cols = [
        p.createCollisionShape(p.GEOM_BOX, halfExtents=h, physicsClientId=client) for h, _ in walls
    ]
    viss = [
        p.createVisualShape(p.GEOM_BOX, halfExtents=h, rgbaColor=white, physicsClientId=client)
        for h, _ in walls
    ]
    door = (WALL / 2, hy, hz)
    cols.append(
        p.createCollisionShape(
            p.GEOM_BOX, halfExtents=door, collisionFramePosition=(0, hy, 0), physicsClientId=client
        )
    )
    viss.append(
        p.createVisualShape(
            p.GEOM_BOX,
            halfExtents=door,
            visualFramePosition=(0, hy, 0),
            rgbaColor=(0.8, 0.8, 0.85, 1.0),
            physicsClientId=client,
        )
    )
    links = len(cols)
    return int(
        p.createMultiBody(
            baseMass=0.0,
            baseCollisionShapeIndex=-1,
            baseVisualShapeIndex=-1,
            basePosition=(*FRIDGE_CENTRE, hz),
            linkMasses=[0.0] * (links - 1) + [1.0],
            linkCollisionShapeIndices=cols,
            linkVisualShapeIndices=viss,
            linkPositions=[o for _, o in walls] + [(-hx - WALL / 2, -hy, 0.0)],
            linkOrientations=[(0, 0, 0, 1)] * links,
            linkInertialFramePositions=[(0, 0, 0)] * (links - 1) + [(0.0, hy, 0.0)],
            linkInertialFrameOrientations=[(0, 0, 0, 1)] * links,
            linkParentIndices=[0] * links,
            linkJointTypes=[p.JOINT_FIXED] * (links - 1) + [p.JOINT_REVOLUTE],
            linkJointAxis=[(0, 0, 1)] * links,
            physicsClientId=client,
        )
    )


@dataclass
class Scene:
    client: int
    targets: dict[str, Target]
    fridge: int
    door_joint: int = 6

    def set_door(self, opened: bool) -> None:
        angle = math.radians(100.0) if opened else 0.0
        p.resetJointState(self.fridge, self.door_joint, angle, physicsClientId=self.client)

    def centre(self, name: str) -> np.ndarray:
        position, _ = p.getBasePositionAndOrientation(
            self.targets[name].body, physicsClientId=self.client
        )
        return np.asarray(position)

    def move(self, name: str, position: Vec) -> None:
        body = self.targets[name].body
        _, orientation = p.getBasePositionAndOrientation(body, physicsClientId=self.client)
        p.resetBasePositionAndOrientation(body, position, orientation, physicsClientId=self.client)


@pytest.fixture(scope="module")
def scene() -> Iterator[Scene]:
    client = p.connect(p.DIRECT)
    try:
        make_box(client, (5.0, 5.0, 0.01), (0.0, 0.0, -0.01), (0.6, 0.55, 0.5, 1.0))
        make_box(client, (0.4, 0.6, 0.02), (1.0, 0.0, 0.72), (0.55, 0.35, 0.2, 1.0))
        targets: dict[str, Target] = {}

        def box(name: str, half: Vec, xy: tuple[float, float], rgba: Colour, yaw: float) -> None:
            position = (xy[0], xy[1], TABLE_TOP + half[2])
            body = make_box(client, half, position, rgba, yaw)
            targets[name] = Target(body, name, name.split("-")[0], np.array(half), "box")

        def cylinder(name: str, size: Vec, xy: tuple[float, float], rgba: Colour) -> None:
            position = (xy[0], xy[1], TABLE_TOP + size[2] / 2)
            body = make_cylinder(client, size[0] / 2, size[2], position, rgba)
            targets[name] = Target.of_class(body, name, name.split("-")[0], "cylinder", size)

        box("cereal-1", (0.03, 0.1, 0.15), (0.85, 0.3), (0.9, 0.7, 0.1, 1.0), 0.3)
        box("juice-1", (0.035, 0.035, 0.11), (1.1, -0.3), (1.0, 0.5, 0.0, 1.0), 0.0)
        box("bread-1", (0.1, 0.06, 0.05), (1.15, 0.1), (0.75, 0.5, 0.25, 1.0), -0.5)
        cylinder("cup-1", (0.08, 0.08, 0.1), (0.8, -0.1), (0.2, 0.4, 0.9, 1.0))
        cylinder("pot-1", (0.2, 0.2, 0.14), (1.25, 0.4), (0.3, 0.3, 0.3, 1.0))
        fridge = make_fridge(client)
        milk_half = (0.035, 0.035, 0.1)
        milk = make_box(
            client,
            milk_half,
            (FRIDGE_CENTRE[0] - 0.1, FRIDGE_CENTRE[1], 0.5 + WALL / 2 + milk_half[2]),
            (1.0, 1.0, 1.0, 1.0),
        )
        targets["milk-1"] = Target(milk, "milk-1", "milk", np.array(milk_half))
        yield Scene(client, targets, fridge)
    finally:
        p.disconnect(client)


def table_camera(distance: float, angle: float) -> Camera:
    """The head camera of a base distance m from the table centre, at angle rad, facing it."""
    base = [1.0 - distance * math.cos(angle), -distance * math.sin(angle), 0.0]
    return camera_pose_for(base, angle, target=[1.0, 0.0, 0.8])


def fridge_camera() -> Camera:
    return camera_pose_for([0.9, 0.0, 0.0], 0.0, target=[2.0, 0.0, 0.6])


def mahalanobis2(error: np.ndarray, cov: np.ndarray) -> float:
    return float(error @ np.linalg.solve(cov, error))


@pytest.mark.physics
def test_camera_matrices_match_pybullet() -> None:
    camera = Camera(np.array([0.2, -0.3, 1.4]), np.array([1.5, 0.4, 0.7]))
    view = p.computeViewMatrix([0.2, -0.3, 1.4], [1.5, 0.4, 0.7], [0, 0, 1])
    s = camera.settings
    projection = p.computeProjectionMatrixFOV(s.fov, s.aspect, s.near, s.far)
    assert np.allclose(camera.view_matrix(), np.reshape(view, (4, 4)).T, atol=1e-6)
    assert np.allclose(camera.projection_matrix(), np.reshape(projection, (4, 4)).T, atol=1e-6)


def test_linearise_depth_maps_buffer_ends_to_clip_planes() -> None:
    metres = linearise_depth(np.array([0.0, 1.0]), 0.05, 6.0)
    assert metres == pytest.approx([0.05, 6.0])


@pytest.mark.physics
def test_depth_is_metric_along_the_optical_axis(scene: Scene) -> None:
    eye = np.array([-2.0, 2.0, 1.3])  # over the bare floor, looking straight down
    camera = Camera(eye, eye - [0.0, 0.0, 1.0], up=np.array([1.0, 0.0, 0.0]))
    frame = render(scene.client, camera)
    assert frame.depth.shape == (240, 320)
    assert frame.rgb.shape == (240, 320, 3)
    assert np.allclose(frame.depth, 1.3, atol=2e-3)


@pytest.mark.physics
def test_camera_without_target_looks_ahead_from_the_head() -> None:
    camera = camera_pose_for([1.0, 2.0, 0.0], math.pi / 2)
    assert camera.eye[2] == pytest.approx(1.5)
    direction = camera.target - camera.eye
    assert direction[1] > 0 and abs(direction[0]) < 1e-9 and direction[2] < 0


@pytest.mark.physics
@pytest.mark.parametrize("distance", [0.7, 1.4, 2.1])
def test_visible_objects_are_found_within_3cm_and_covered(scene: Scene, distance: float) -> None:
    scene.set_door(False)
    rng = np.random.default_rng(7)
    seen_whole: set[str] = set()
    for angle in (-0.6, 0.0, 0.6):
        frame = render(scene.client, table_camera(distance, angle))
        for d in detections(scene.client, frame, scene.targets.values(), rng):
            error = d.observation.mean - scene.centre(d.target.name)
            assert mahalanobis2(error, d.observation.cov) < CHI2_3_999, d.target.name
            if d.visible >= 0.9:
                seen_whole.add(d.target.name)
                assert np.linalg.norm(error) < 0.03, (d.target.name, error)
    assert len(seen_whole) >= 4


@pytest.mark.physics
def test_covariance_grows_with_distance(scene: Scene) -> None:
    spreads = []
    for distance in (0.7, 1.5, 2.4):
        frame = render(scene.client, table_camera(distance, 0.0))
        found = detect(scene.client, frame, [scene.targets["cup-1"]], np.random.default_rng(0))
        assert len(found) == 1
        spreads.append(float(np.trace(found[0].cov)))
    assert spreads[0] < spreads[1] < spreads[2]


def test_noise_grows_with_distance_and_with_few_pixels() -> None:
    noise = NoiseModel()
    near, far = noise.sensor_sigmas(0.5, 500), noise.sensor_sigmas(2.5, 500)
    assert far[0] > near[0] and far[1] > near[1]
    few = noise.sensor_sigmas(0.5, 20)
    assert few[0] > near[0] and few[1] > near[1]


@pytest.mark.physics
def test_closed_fridge_hides_what_is_inside(scene: Scene) -> None:
    milk = scene.targets["milk-1"]
    inside = scene.centre("milk-1")
    rng = np.random.default_rng(1)
    scene.set_door(False)
    closed = perceive(scene.client, fridge_camera(), [milk], rng)
    assert closed.observations == ()
    assert not closed.covers(inside)

    scene.set_door(True)
    try:
        opened = perceive(scene.client, fridge_camera(), [milk], rng)
        assert [o.object for o in opened.observations] == ["milk-1"]
        assert np.linalg.norm(opened.observations[0].mean - inside) < 0.03
        # With the milk gone, an open door shows its empty place: the view covers it.
        scene.move("milk-1", (-3.0, -3.0, 0.1))
        empty = perceive(scene.client, fridge_camera(), [milk], rng)
        assert empty.observations == ()
        assert empty.covers(inside)
    finally:
        scene.move("milk-1", tuple(inside))
        scene.set_door(False)


@pytest.mark.physics
def test_perception_is_deterministic_from_its_seed(scene: Scene) -> None:
    camera = table_camera(1.5, 0.3)

    def look(seed: int) -> list[np.ndarray]:
        result = perceive(scene.client, camera, scene.targets.values(), np.random.default_rng(seed))
        return [o.mean for o in result.observations]

    first, again, other = look(3), look(3), look(4)
    assert len(first) >= 3
    assert all(np.array_equal(a, b) for a, b in zip(first, again, strict=True))
    assert not any(np.array_equal(a, b) for a, b in zip(first, other, strict=True))


@pytest.mark.physics
def test_observations_carry_label_instance_task_and_time(scene: Scene) -> None:
    result = perceive(
        scene.client,
        table_camera(1.5, 0.0),
        [scene.targets["juice-1"]],
        np.random.default_rng(0),
        time=12.5,
        task="breakfast",
    )
    (seen,) = result.observations
    assert (seen.label, seen.object, seen.action, seen.task, seen.time) == (
        "juice",
        "juice-1",
        "seen",
        "breakfast",
        12.5,
    )
    assert len(result.views) == 1


def test_surface_offset_of_a_box_seen_head_on_is_its_half_depth() -> None:
    target = Target(1, "juice-1", "juice", np.array([0.03, 0.04, 0.1]))
    offset, area = surface_offset(target, np.eye(3), np.array([1.0, 0.0, 0.0]))
    assert offset == pytest.approx([-0.03, 0.0, 0.0])
    assert area == pytest.approx(0.08 * 0.2)


def test_surface_offset_of_a_cylinder_seen_side_on_is_a_quarter_pi_radius() -> None:
    target = Target(1, "cup-1", "cup", np.array([0.04, 0.04, 0.05]), "cylinder")
    offset, _ = surface_offset(target, np.eye(3), np.array([0.0, 1.0, 0.0]))
    assert offset == pytest.approx([0.0, -math.pi / 4 * 0.04, 0.0])


@pytest.mark.physics
def test_save_png_writes_each_image(scene: Scene, tmp_path: object) -> None:
    from pathlib import Path

    frame = render(scene.client, table_camera(1.5, 0.0))
    for what in ("rgb", "depth", "segmentation"):
        path = Path(str(tmp_path)) / f"{what}.png"
        save_png(frame, str(path), what)
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError, match="rgb, depth or segmentation"):
        save_png(frame, str(Path(str(tmp_path)) / "x.png"), "normals")


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: CameraSettings(width=4), "at least 8×8 pixels, got 4×240"),
        (lambda: CameraSettings(fov=0.0), "fov must be between 1 and 170 degrees, got 0.0"),
        (lambda: CameraSettings(near=2.0, far=1.0), "need 0 < near < far, got near=2.0, far=1.0"),
        (lambda: Camera(np.zeros(3), np.zeros(3)), "camera target must differ from its eye"),
        (
            lambda: Camera(np.zeros(3), np.array([0.0, 0.0, -1.0])),
            "camera up vector must not be parallel to the viewing direction",
        ),
        (
            lambda: Target(1, "x", "x", np.ones(3), "sphere"),
            "shape must be one of box, cylinder, got 'sphere'",
        ),
        (
            lambda: Target(1, "x", "x", np.array([0.1, 0.0, 0.1])),
            r"half_extents must be positive, got \[0.1, 0.0, 0.1\]",
        ),
        (lambda: Target(1, "x", "", np.ones(3)), "a target needs a class label"),
        (lambda: NoiseModel(model_sigma=0.0), "noise standard deviations must be non-negative"),
        (lambda: NoiseModel(min_pixels=0), "pixel counts must be at least 1"),
        (lambda: NoiseModel(min_visible=1.5), r"min_visible must be a fraction in \[0, 1\]"),
    ],
)
def test_bad_settings_are_rejected(make: object, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        make()  # type: ignore[operator]


@pytest.mark.physics
def test_the_kitchen_sees_into_its_fridge_only_with_the_door_open() -> None:
    from pathlib import Path

    from sim.kitchen import Kitchen

    scene = Path(__file__).parent.parent / "data" / "sim" / "small_kitchen.toml"
    with Kitchen(scene, seed=0) as kitchen:
        inside = {n for n, o in kitchen.truth.objects.items() if o.label in ("milk", "juice")}
        assert kitchen.move_to("fridge").success
        closed = kitchen.perceive()
        assert not {o.object for o in closed.observations} & inside
        assert not any(closed.covers(kitchen.truth.position(n)) for n in inside)
        assert kitchen.open("fridge-door").success
        opened = kitchen.perceive()
        truth = kitchen.truth
        sightings = [o for o in opened.observations if o.object in inside]
        assert {o.object for o in sightings} == inside
        errors = [float(np.linalg.norm(o.mean - truth.position(o.object))) for o in sightings]
        # A board may hide part of one; its covariance says so. Whole ones are within 3 cm.
        assert min(errors) < 0.03, errors
        for o in sightings:
            error = o.mean - truth.position(o.object)
            assert mahalanobis2(error, o.cov) < CHI2_3_999, (o.object, error)


@pytest.mark.physics
def test_hidden_bodies_are_left_out_of_the_frame_and_restored(scene: Scene) -> None:
    camera = table_camera(1.4, 0.0)
    juice = scene.targets["juice-1"]
    position = scene.centre("juice-1")
    # A screen between the camera and the juice.
    screen = make_box(
        scene.client,
        (0.01, 0.15, 0.15),
        (position[0] - 0.15, position[1], position[2]),
        (0.1, 0.6, 0.1, 1.0),
    )
    try:
        before = render(scene.client, camera)
        assert detect(scene.client, before, [juice], np.random.default_rng(0)) == ()
        through = render(scene.client, camera, hidden=[screen])
        assert screen not in through.segmentation
        assert len(detect(scene.client, through, [juice], np.random.default_rng(0))) == 1
        again = render(scene.client, camera)
        assert np.array_equal(again.rgb, before.rgb)
        assert np.array_equal(again.segmentation, before.segmentation)
    finally:
        p.removeBody(screen, physicsClientId=scene.client)


def test_a_camera_looking_straight_down_takes_the_heading_as_up() -> None:
    camera = camera_pose_for([0.0, 0.0, 0.0], 0.0, target=[-0.04, 0.0, 0.2])
    assert camera.up == pytest.approx([1.0, 0.0, 0.0])
    view = camera.view_matrix()
    assert view[2, :3] == pytest.approx([0.0, 0.0, 1.0])  # the camera's −z points down


@pytest.mark.physics
def test_the_view_covers_the_table_in_sight_but_not_behind_the_camera(scene: Scene) -> None:
    result = perceive(scene.client, table_camera(1.4, 0.0), [], np.random.default_rng(0))
    assert result.observations == ()
    assert result.covers([1.0, -0.45, TABLE_TOP])  # bare table top in front
    assert not result.covers([-2.0, 0.0, 1.0])  # behind the camera
    assert not result.covers([1.0, -0.45, TABLE_TOP - 0.2])  # under the table top


@pytest.mark.physics
def test_a_hidden_body_of_several_colours_stays_drawn_and_keeps_them(scene: Scene) -> None:
    c = scene.client
    visual = p.createVisualShapeArray(
        shapeTypes=[p.GEOM_BOX, p.GEOM_BOX],
        halfExtents=[[0.05, 0.05, 0.05], [0.03, 0.03, 0.03]],
        rgbaColors=[[1, 0, 0, 1], [0, 1, 0, 1]],
        visualFramePositions=[[0, 0, 0], [0, 0, 0.08]],
        physicsClientId=c,
    )
    body = p.createMultiBody(0, -1, visual, [1.0, -0.45, TABLE_TOP + 0.05], physicsClientId=c)
    try:
        before = [d[7] for d in p.getVisualShapeData(body, physicsClientId=c)]
        frame = render(c, table_camera(1.4, 0.0), hidden=[body])
        assert body in frame.segmentation
        assert [d[7] for d in p.getVisualShapeData(body, physicsClientId=c)] == before
    finally:
        p.removeBody(body, physicsClientId=c)
