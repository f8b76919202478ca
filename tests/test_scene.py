"""Scene files: loading, overrides and one-line errors that name the key."""

from __future__ import annotations

import subprocess
import sys

import pytest

from fishway import dump_toml, scene_from_tree, scene_to_tree
from mps import Scene, SceneError, load_scene

from .conftest import ROOT, SCENES, scene


@pytest.mark.parametrize("name", ["dam_break", "still_tank"])
def test_shipped_scenes_load(name):
    s = scene(name)
    assert isinstance(s, Scene)
    assert s.geometry.d0 > 0


def test_round_trip_through_toml():
    s = scene("dam_break")
    import tomllib

    again = scene_from_tree(tomllib.loads(dump_toml(scene_to_tree(s))))
    assert again == s


def test_override_changes_value_and_type_checks():
    s = scene("dam_break", "geometry.d0=0.005", "numerics.pressure.solver=direct", "geometry.fluid.0.x=[0.0, 0.1]")
    assert s.geometry.d0 == 0.005
    assert s.numerics.pressure.solver == "direct"
    assert s.geometry.fluid[0].x == (0.0, 0.1)


def test_an_effect_is_declared_and_undeclared_from_the_command_line():
    s = scene("dam_break", 'effects.turbulence={model="k_epsilon"}')
    assert s.effects.turbulence.model == "k_epsilon"
    assert scene("dam_break", "effects.viscosity=false").effects.viscosity is None
    laminar = scene("dam_break", 'effects.turbulence={model="k_epsilon"}', "effects.turbulence=false")
    assert laminar.effects.turbulence is None and laminar == scene("dam_break")
    with pytest.raises(SceneError, match="effects.viscosity"):
        scene("dam_break", "effects.viscosity=true")  # only false undeclares; true is not a table


@pytest.mark.parametrize(
    "override, key",
    [
        ("geometry.d0=0", "geometry.d0"),
        ("geometry.d0=-0.01", "geometry.d0"),
        ("numerics.re_number_density=1.0", "numerics.re_number_density"),  # re <= d0
        ("numerics.re_laplacian=0.5", "numerics.re_laplacian"),
        ("numerics.beta=1.5", "numerics.beta"),
        ("geometry.fluid.0.x=[0.0, 9.0]", "geometry.fluid[0]"),  # water outside the tank
        ("geometry.fluid.0.x=[0.1, 0.1]", "geometry.fluid[0].x"),  # zero particles
        ("geometry.d0=\"fine\"", "geometry.d0"),  # wrong type
        ("numerics.pressure.solver=magic", "numerics.pressure.solver"),
        ("numerics.gradient=upwind", "numerics.gradient"),
        ("geometry.colour=3", "geometry.colour"),  # unknown key
        ("run.end_time=-1", "run.end_time"),
        ("effects.gravity.acceleration=[0.0]", "effects.gravity.acceleration"),
    ],
)
def test_bad_values_name_the_key(override, key):
    with pytest.raises(SceneError) as e:
        scene("dam_break", override)
    msg = str(e.value)
    assert key in msg and "\n" not in msg


def test_missing_file_and_bad_toml(tmp_path):
    with pytest.raises(SceneError, match="nope.toml: missing"):
        load_scene(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[scene\nname=1")
    with pytest.raises(SceneError, match="not valid TOML"):
        load_scene(bad)


def test_missing_required_key(tmp_path):
    text = (SCENES / "dam_break.toml").read_text().replace("end_time = 0.6", "")
    p = tmp_path / "s.toml"
    p.write_text(text)
    with pytest.raises(SceneError, match="run.end_time: missing"):
        load_scene(p)


def test_cli_bad_input_is_one_line_without_traceback(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "mps", "run", str(SCENES / "dam_break.toml"), "--set", "geometry.d0=-1",
         "--out", str(tmp_path / "x")],
        cwd=ROOT, capture_output=True, text=True,
    )
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    assert "geometry.d0" in r.stderr and len(r.stderr.strip().splitlines()) == 1
