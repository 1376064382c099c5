"""Sidecar and URDF values: every bad one is refused by name, none is ignored.

The five-bar's files are copied to a temporary folder and edited: its sidecar
(YAML text, or the mapping re-dumped), or its URDF. Messages are compared in full,
since users read them.
"""

from __future__ import annotations

import pytest
import yaml
from conftest import ROBOTS_DIR

from parallel_adaptive import DescriptionError, load_robot
from parallel_adaptive.description import load_description
from parallel_adaptive.scenarios import load_scenario
from parallel_adaptive.yaml_loader import MAX_BYTES, MAX_DEPTH

FIVE_BAR = ROBOTS_DIR / "five_bar"
SIDECAR_TEXT = (FIVE_BAR / "five_bar.yaml").read_text()
URDF_TEXT = (FIVE_BAR / "five_bar.urdf").read_text()
#: Link AB's inertia in five_bar.urdf (a rod along x).
AB_INERTIA = ('ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0005669999999999999" iyz="0.0" '
              'izz="0.0005669999999999999"')


@pytest.fixture
def write_sidecar(tmp_path):
    """write_sidecar(edit=None, text=None, urdf=None) -> path of an edited five-bar sidecar.

    ``edit`` changes the sidecar's mapping, ``text`` replaces its text, ``urdf``
    replaces the text of five_bar.urdf.
    """

    def write(edit=None, text=None, urdf=None):
        (tmp_path / "five_bar.urdf").write_text(URDF_TEXT if urdf is None else urdf)
        path = tmp_path / "five_bar.yaml"
        if text is None:
            content = yaml.safe_load(SIDECAR_TEXT)
            if edit is not None:
                edit(content)
            text = yaml.safe_dump(content, sort_keys=False)
        path.write_text(text)
        return path

    return write


def refused(path, message: str, key: str | None = None) -> DescriptionError:
    """The DescriptionError of loading ``path``: its message after the file and key."""
    with pytest.raises(DescriptionError) as info:
        load_robot(path)
    where = f"{path}" + (f", key '{key}'" if key else "")
    assert str(info.value) == f"{where}: {message}"
    assert info.value.key == key
    return info.value


def scenario(name="setpoint"):
    """An edit of the five-bar's scenario ``name``: scenario(name)(function of the scenario mapping)."""
    return lambda change: lambda d: change(d["scenarios"][name])


# -- YAML ----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        pytest.param("name: five_bar\n", "name: five_bar\nname: other\n",
                     "duplicate key 'name' at line 8, column 1 (first given at line 7): a key may be given once "
                     "per mapping", id="top-level"),
        pytest.param("    duration: 20.0\n  circle:", "    duration: 20.0\n    duration: 5.0\n  circle:",
                     "duplicate key 'duration' at line 50, column 5 (first given at line 49): a key may be given "
                     "once per mapping", id="in-a-scenario"),
        pytest.param("{l11: 0.18,", "{l11: 0.18, l11: 0.17,",
                     "duplicate key 'l11' at line 34, column 26 (first given at line 34): a key may be given once "
                     "per mapping", id="in-a-flow-mapping"),
    ],
)
def test_duplicate_keys_are_refused(write_sidecar, old, new, message):
    assert old in SIDECAR_TEXT
    refused(write_sidecar(text=SIDECAR_TEXT.replace(old, new, 1)), message)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        pytest.param("a: &x [1, 2]\nb: *x\n",
                     "alias *x at line 2, column 4: aliases are not accepted (they can expand without bound); "
                     "write the value out", id="alias"),
        pytest.param("".join(f"l{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * 9) + "]\n" for i in range(1, 10))
                     .replace("*l0", "lol"),
                     "alias *l1 at line 2, column 10: aliases are not accepted (they can expand without bound); "
                     "write the value out", id="alias-bomb"),
        pytest.param("a: {x: 1}\nb:\n  <<: {y: 2}\n",
                     "merge key << at line 3, column 3: merge keys are not accepted; write the keys out", id="merge"),
        pytest.param("name: five_bar\nyes: 1\n",
                     "key yes at line 2, column 1: keys are names, not booleans; put it in quotes", id="bool-key"),
        pytest.param("initial_guess: {1: 0.5}\n",
                     "key 1 at line 1, column 17: keys are names, not integers; put it in quotes", id="int-key"),
        pytest.param("a: " + "[" * (MAX_DEPTH + 5) + "]" * (MAX_DEPTH + 5) + "\n",
                     f"nesting deeper than {MAX_DEPTH} levels at line 1, column {MAX_DEPTH + 3} is not accepted",
                     id="deep"),
    ],
)
def test_yaml_the_loader_refuses(write_sidecar, text, message):
    refused(write_sidecar(text=text), message)


def test_an_anchor_without_alias_is_plain_yaml(write_sidecar):
    path = write_sidecar(text=SIDECAR_TEXT.replace("name: five_bar", "name: &n five_bar"))
    assert load_description(path).name == "five_bar"


def test_a_large_file_is_refused(write_sidecar):
    path = write_sidecar(text=SIDECAR_TEXT + "#" * MAX_BYTES)
    refused(path, "the sidecar is larger than 1 MiB; is it the right file?")


def test_a_binary_file_is_refused(write_sidecar):
    path = write_sidecar()
    path.write_bytes(b"name: \xff\xfe\n")
    refused(path, "the sidecar is not UTF-8 text (byte 0xff at offset 6)")


def test_exponents_without_a_dot_are_numbers(write_sidecar):
    """YAML 1.1 reads 1e1 as a string; the loader reads it as YAML 1.2 does."""
    path = write_sidecar(text=SIDECAR_TEXT.replace("duration: 20.0", "duration: 1e1", 1))
    assert load_scenario(load_robot(path), "setpoint").duration == 10.0


def test_the_shipped_sidecars_pass_the_checks():
    for folder in sorted(p for p in ROBOTS_DIR.iterdir() if p.is_dir()):
        for sidecar in folder.glob("*.yaml"):
            assert load_description(sidecar).name == folder.name
