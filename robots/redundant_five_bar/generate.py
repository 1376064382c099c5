"""Write redundant_five_bar.urdf from the 'actual' parameter set of redundant_five_bar.yaml.

Run ``python robots/redundant_five_bar/generate.py`` after changing the sidecar's values.
"""

from pathlib import Path

from parallel_adaptive.description import urdf_writer as uw
from parallel_adaptive.description.yaml_loader import load_yaml_file

HERE = Path(__file__).resolve().parent
#: Height of the third leg's base joint F above the base line [m].
TOP = 0.5


def main() -> Path:
    sidecar = load_yaml_file(HERE / "redundant_five_bar.yaml")
    values = sidecar["parameter_sets"][sidecar["urdf_parameter_set"]]
    length, mass = values["lengths"], values["masses"]
    links = [
        uw.body_link("base", sphere=0.008),
        uw.rod_link("AB", mass["AB"], (length["l11"], 0.0, 0.0)),
        uw.rod_link("BC", mass["BC"], (length["l12"], 0.0, 0.0)),
        uw.rod_link("DE", mass["DE"], (length["l21"], 0.0, 0.0)),
        uw.rod_link("CD", mass["CD"], (length["l22"], 0.0, 0.0)),
        uw.rod_link("FG", mass["FG"], (length["l31"], 0.0, 0.0)),
        uw.rod_link("GC", mass["GC"], (length["l32"], 0.0, 0.0)),
        uw.body_link("C", sphere=0.008),
        uw.body_link("C_right"),
        uw.body_link("C_top"),
    ]
    joints = [
        uw.joint("A", "base", "AB"),
        uw.joint("B", "AB", "BC", xyz=(length["l11"], 0.0, 0.0)),
        uw.joint("C_tip", "BC", "C", xyz=(length["l12"], 0.0, 0.0), kind="fixed"),
        uw.joint("E", "base", "DE", xyz=(2.0 * length["l0"], 0.0, 0.0)),
        uw.joint("D", "DE", "CD", xyz=(length["l21"], 0.0, 0.0)),
        uw.joint("C_right_tip", "CD", "C_right", xyz=(length["l22"], 0.0, 0.0), kind="fixed"),
        uw.joint("F", "base", "FG", xyz=(length["l0"], TOP, 0.0)),
        uw.joint("G", "FG", "GC", xyz=(length["l31"], 0.0, 0.0)),
        uw.joint("C_top_tip", "GC", "C_top", xyz=(length["l32"], 0.0, 0.0), kind="fixed"),
    ]
    return uw.write("redundant_five_bar", links, joints, HERE / "redundant_five_bar.urdf")


if __name__ == "__main__":
    print(f"wrote {main()}")
