"""Write five_bar.urdf from the 'actual' parameter set of five_bar.yaml.

Run ``python robots/five_bar/generate.py`` after changing the sidecar's values.
"""

from pathlib import Path

from parallel_adaptive.description import urdf_writer as uw
from parallel_adaptive.description.yaml_loader import load_yaml_file

HERE = Path(__file__).resolve().parent


def main() -> Path:
    sidecar = load_yaml_file(HERE / "five_bar.yaml")
    values = sidecar["parameter_sets"][sidecar["urdf_parameter_set"]]
    length, mass = values["lengths"], values["masses"]
    links = [
        uw.body_link("base", sphere=0.008),
        uw.rod_link("AB", mass["AB"], (length["l11"], 0.0, 0.0)),
        uw.rod_link("BC", mass["BC"], (length["l12"], 0.0, 0.0)),
        uw.rod_link("DE", mass["DE"], (length["l21"], 0.0, 0.0)),
        uw.rod_link("CD", mass["CD"], (length["l22"], 0.0, 0.0)),
        uw.body_link("C", sphere=0.008),
        uw.body_link("C_right"),
    ]
    joints = [
        uw.joint("A", "base", "AB"),
        uw.joint("B", "AB", "BC", xyz=(length["l11"], 0.0, 0.0)),
        uw.joint("C_tip", "BC", "C", xyz=(length["l12"], 0.0, 0.0), kind="fixed"),
        uw.joint("E", "base", "DE", xyz=(2.0 * length["l0"], 0.0, 0.0)),
        uw.joint("D", "DE", "CD", xyz=(length["l21"], 0.0, 0.0)),
        uw.joint("C_right_tip", "CD", "C_right", xyz=(length["l22"], 0.0, 0.0), kind="fixed"),
    ]
    return uw.write("five_bar", links, joints, HERE / "five_bar.urdf")


if __name__ == "__main__":
    print(f"wrote {main()}")
