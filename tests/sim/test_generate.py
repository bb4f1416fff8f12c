"""Generated kitchens: seeded, varied, along the walls, and every place within reach."""

from __future__ import annotations

from pathlib import Path

import pytest

from sim.generate import GenerateError, draw_scene, generate_scene
from sim.scene import load_scene, parse_scene

pytestmark = [pytest.mark.physics]


def test_a_seed_always_draws_the_same_kitchen_and_seeds_differ() -> None:
    assert draw_scene(3) == draw_scene(3)
    scenes = [parse_scene(draw_scene(seed)) for seed in range(12)]
    rooms = {s.room for s in scenes}
    assert len(rooms) > 6
    yaws = {f.yaw for s in scenes for f in s.furniture}
    assert {0.0, 90.0, 270.0} <= yaws  # units along the back and both side walls
    with_drawer = [s for s in scenes if "drawer" in s.places()]
    with_second_shelf = [s for s in scenes if "shelf2" in s.places()]
    assert 0 < len(with_drawer) < 12 and 0 < len(with_second_shelf) < 12


@pytest.mark.parametrize("seed", range(12))
def test_a_drawn_kitchen_stands_along_its_walls_with_room_for_every_stand(seed: int) -> None:
    scene = parse_scene(draw_scene(seed))
    x0, _, x1, y1 = scene.room
    for f in scene.furniture:
        _, depth, height = f.size
        if f.kind == "table":
            continue
        # against its wall, facing into the room
        if f.yaw == 0:
            assert f.position[1] + depth / 2 == pytest.approx(y1)
        elif f.yaw == 90:
            assert f.position[0] - depth / 2 == pytest.approx(x0)
        else:
            assert f.yaw == 270 and f.position[0] + depth / 2 == pytest.approx(x1)
        # boards at heights the Panda reaches well, the drawer well below the worktop
        assert all(abs(b - 0.95) <= 0.021 or abs(b - 1.3) <= 0.021 for b in f.boards)
        if f.drawer is not None:
            assert f.drawer.bottom + f.drawer.height <= height - 0.1
    homes = {cls: scene.home(cls) for cls in ("knife", "milk", "cup")}
    assert homes["milk"] == "fridge" and homes["cup"] == "shelf"
    assert homes["knife"] == ("drawer" if "drawer" in scene.places() else "counter")
    assert all(o.place == scene.home(o.cls) for o in scene.objects)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2])
def test_a_generated_kitchen_loads_renders_and_reaches_every_place(
    seed: int, tmp_path: Path
) -> None:
    from sim.kitchen import Kitchen
    from sim.render import render_kitchen

    path = tmp_path / "scene.toml"
    path.write_text(generate_scene(seed), encoding="utf-8")
    scene = load_scene(path)
    with Kitchen(scene, seed=4) as kitchen:
        truth = kitchen.truth
        assert set(truth.places) == set(scene.places())
        for obj in scene.objects:  # every object laid out at its place, within reach
            assert truth.place_of(obj.name) == obj.place, obj.name
        picture = render_kitchen(kitchen, tmp_path / "kitchen.png", 160, 100)
        assert Path(picture).stat().st_size > 1000


def test_a_bad_seed_is_refused() -> None:
    with pytest.raises(GenerateError, match="whole number"):
        generate_scene(-1)
