import json
from pathlib import Path

import numpy as np
import pytest

from executive.cli import main
from groundsym.grounding.teacher import OracleTeacher


@pytest.mark.physics
def test_sim_places_writes_volumes_an_oracle_can_answer_from(tmp_path: Path) -> None:
    out = tmp_path / "places.json"
    assert main(["sim", "places", "-o", str(out)]) == 0
    data = json.loads(out.read_text())
    assert {"fridge", "table", "cupboard", "shelf", "counter", "drawer"} <= set(data)
    for box in data.values():
        assert np.all(np.array(box["max"]) > np.array(box["min"]))
    OracleTeacher.load(out)  # the teacher reads the file as written


def test_sim_places_refuses_a_missing_scene(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "places.json"
    assert main(["sim", "places", "--scene", str(tmp_path / "nope.toml"), "-o", str(out)]) == 2
    assert capsys.readouterr().err == (
        f"groundsym sim: --scene {tmp_path / 'nope.toml'}: no such file\n"
    )
    assert not out.exists()
