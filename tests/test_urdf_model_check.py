"""A URDF loads into the model the file describes, or not at all (issue 16, item 2; size guard of item 5).

Each case is one in which the old code built a model other than the file's
without a word (a mass Pinocchio's parser cannot read, a DTD entity, a name
the two XML parsers read differently, a loop of links beside the tree), a
direct check of the comparison of model and file, or the joint-count guard.
"""

import time
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

pin = pytest.importorskip("pinocchio")

from cpptp.errors import ModelFileError  # noqa: E402
from cpptp.robots import from_urdf  # noqa: E402
from cpptp.robots.urdf_model import check_model_matches_file  # noqa: E402
from cpptp.robots.urdf_xml import read_urdf  # noqa: E402

import urdf_texts as u  # noqa: E402

UR5 = Path(__file__).resolve().parents[1] / "cpptp" / "robots" / "models" / "ur5.urdf"


def file_masses(text):
    """{moving joint name, or None for the root: kg it carries}, by the file alone (recursive walk)."""
    root = ET.fromstring(text)
    joints = {j.find("child").get("link"): j for j in root.findall("joint")}

    def body(link):
        j = joints.get(link)
        if j is None:
            return None
        return j.get("name") if j.get("type") != "fixed" else body(j.find("parent").get("link"))

    out = {}
    for el in root.findall("link"):
        mass = el.find("inertial/mass")
        key = body(el.get("name"))
        out[key] = out.get(key, 0.0) + (0.0 if mass is None else float(mass.get("value")))
    return out


def model_masses(model):
    return {None if j == 0 else model.names[j]: model.inertias[j].mass for j in range(model.njoints)}


# -- numbers: Pinocchio builds a massless link from one it cannot read ---------------------------

@pytest.mark.parametrize("digits", ["４.0", "٤.0"])   # fullwidth and Arabic-Indic digits: Python reads them
def test_a_mass_pinocchio_cannot_read_is_refused_and_the_good_one_loads_as_the_file_says(tmp_path, digits):
    good = UR5.read_text()
    assert '<mass value="4.0"/>' in good
    bad = good.replace('<mass value="4.0"/>', f'<mass value="{digits}"/>', 1)
    # Pinocchio alone builds the file's base link without its 4 kg (a message on stderr only)
    assert model_masses(pin.buildModelFromXML(bad))[None] == pytest.approx(0.0)
    with pytest.raises(ModelFileError, match=rf"bad\.urdf.*link 'base_link' <inertial>: <mass value='{digits}'> "
                                             "must be a number"):
        from_urdf(u.write(tmp_path, "bad.urdf", bad), "tool0")
    # the good variant: every body of the built model carries the file's masses
    robot = from_urdf(u.write(tmp_path, "good.urdf", good), "tool0")
    expected = file_masses(good)
    assert expected[None] == 4.0 and set(expected) == {None, *robot.joint_names}
    assert model_masses(robot.model) == pytest.approx(expected, rel=1e-12)


# -- DTDs: Python's parser expands entities, Pinocchio's does not ------------------------------

def test_a_dtd_entity_is_refused_naming_the_file(tmp_path):
    path = u.write(tmp_path, "entity.urdf", u.DTD_ENTITY)
    # what the old code built: the checks saw 'j2', the model kept '&jn;'
    assert list(pin.buildModelFromXML(u.DTD_ENTITY).names)[1:] == ["j1", "&jn;"]
    for locked in (None, {"j2": 0.0}):       # locking 'j2' raised a raw IndexError
        with pytest.raises(ModelFileError, match=r"entity\.urdf': the URDF declares a DTD \(<!DOCTYPE robot "
                                                 r"\.\.\.>\); Pinocchio's URDF parser does not expand"):
            from_urdf(path, "b", locked_joints=locked)


def test_an_entity_bomb_is_refused_before_it_expands(tmp_path):
    path = u.write(tmp_path, "bomb.urdf", u.ENTITY_BOMB)
    start = time.perf_counter()
    with pytest.raises(ModelFileError, match=r"bomb\.urdf': the URDF declares a DTD"):
        from_urdf(path, "base")
    assert time.perf_counter() - start < 1.0


def test_an_external_doctype_is_refused_too(tmp_path):
    text = u.one_joint().replace("<robot", '<!DOCTYPE robot SYSTEM "robot.dtd">\n<robot', 1)
    with pytest.raises(ModelFileError, match=r"ext\.urdf': the URDF declares a DTD"):
        from_urdf(u.write(tmp_path, "ext.urdf", text), "t")


# -- one parse: Pinocchio reads the tree the checks read ------------------------------------------

TAB_NAME = u.one_joint(name="j\t1")    # a literal tab: Python's parser reads a blank, Pinocchio's a tab


def test_the_check_catches_a_name_the_two_parsers_read_differently():
    """Pinocchio handed the file's own text (the old code) keeps the tab; the check names both names."""
    model = pin.buildModelFromXML(TAB_NAME)
    assert list(model.names)[1:] == ["j\t1"]
    with pytest.raises(ModelFileError, match=r"arm: the model Pinocchio built is not the file's: the file's "
                                             r"moving joints are 'j 1', the model's are 'j\\t1'"):
        check_model_matches_file(model, read_urdf(TAB_NAME, "arm"), {}, "arm")


def test_a_name_loads_as_the_checks_read_it(tmp_path):
    assert from_urdf(u.write(tmp_path, "tab.urdf", TAB_NAME), "t").joint_names == ("j 1",)
    two = u.robot(u.link("base"), u.joint("j\t1", "base", "a"), u.link("a", u.inertial()),
                  u.joint("j2", "a", "b", axis="0 1 0"), u.link("b", u.inertial()))
    robot = from_urdf(u.write(tmp_path, "tab2.urdf", two), "b", locked_joints={"j 1": 0.5})  # was IndexError
    assert robot.joint_names == ("j2",)


def test_a_loop_beside_the_tree_is_refused_naming_its_links(tmp_path):
    # Pinocchio builds the tree and drops links b, c and joints j2, j3 without a word
    assert list(pin.buildModelFromXML(u.LOOP).names)[1:] == ["j1"]
    with pytest.raises(ModelFileError, match=r"loop\.urdf': links 'b', 'c' form a loop of joints that does not "
                                             "reach the root link 'base'"):
        from_urdf(u.write(tmp_path, "loop.urdf", u.LOOP), "a")


# -- the comparison itself, on models made to differ ------------------------------------------------

def _with_mass(model, joint, mass):
    inertia = model.inertias[joint]
    model.inertias[joint] = pin.Inertia(mass, inertia.lever, inertia.inertia)


def test_the_check_names_a_body_whose_mass_differs():
    description = read_urdf(u.one_joint(), "arm")
    model = pin.buildModelFromXML(description.model_text)
    check_model_matches_file(model, description, {}, "arm")      # as built: the file's
    _with_mass(model, 1, 1.0)                                     # link t's 2 kg lost
    with pytest.raises(ModelFileError, match=r"arm: the model Pinocchio built is not the file's: joint 'j1' "
                                             r"carries links 'a', 't' of 3\.0 kg in the file, 1\.0 kg in the model$"):
        check_model_matches_file(model, description, {}, "arm")
    _with_mass(model, 1, 3.0 * (1 + 1e-11))                       # summation-order rounding is forgiven
    check_model_matches_file(model, description, {}, "arm")


def test_the_check_follows_locked_joints_into_their_parent_body():
    description = read_urdf(u.chain(3), "chain")
    full = pin.buildModelFromXML(description.model_text)
    model = pin.buildReducedModel(full, [1], pin.neutral(full))   # j1 locked: l1 rides on the root
    check_model_matches_file(model, description, {"j1": 0.0}, "chain")
    _with_mass(model, 0, 0.0)
    with pytest.raises(ModelFileError, match=r"the root \(the links fixed to the world\) carries links 'l0', 'l1' "
                                             r"of 1\.0 kg in the file, 0\.0 kg in the model"):
        check_model_matches_file(model, description, {"j1": 0.0}, "chain")


def test_the_check_names_a_joint_that_hangs_elsewhere():
    """Same names and masses, another tree: j2 on the root instead of on j1."""
    description = read_urdf(u.chain(2), "chain")
    other = u.chain(2).replace('<parent link="l1"/><child link="l2"/>', '<parent link="l0"/><child link="l2"/>')
    with pytest.raises(ModelFileError, match=r"joint 'j2' hangs from joint 'j1' in the file, from the root "
                                             r"\(the links fixed to the world\) in the model"):
        check_model_matches_file(pin.buildModelFromXML(other), description, {}, "chain")


def test_from_urdf_refuses_a_model_that_lost_a_mass(tmp_path, monkeypatch):
    """Whatever Pinocchio's parser drops in a future version, from_urdf compares before it returns."""
    build = pin.buildModelFromXML

    def dropping(text, *args):
        model = build(text, *args)
        _with_mass(model, 1, 1.0)
        return model

    monkeypatch.setattr(pin, "buildModelFromXML", dropping)
    with pytest.raises(ModelFileError, match=r"one\.urdf': the model Pinocchio built is not the file's: joint "
                                             r"'j1' carries links 'a', 't' of 3\.0 kg in the file, 1\.0 kg"):
        from_urdf(u.write(tmp_path, "one.urdf", u.one_joint()), "t")


# -- the joint-count guard -----------------------------------------------------------------------------

class _Built(BaseException):
    """Raised if Pinocchio is asked to build (not an Exception, so nothing wraps it)."""


def test_a_3000_joint_urdf_is_refused_before_pinocchio_builds(tmp_path, monkeypatch):
    path = u.write(tmp_path, "chain3000.urdf", u.chain(3000))

    def build(*args):
        raise _Built

    monkeypatch.setattr(pin, "buildModelFromXML", build)
    start = time.perf_counter()
    with pytest.raises(ModelFileError, match=r"chain3000\.urdf': moving joints = 3000 needs 3000 joints "
                                             r"\(Pinocchio's workspace grows with the cube of their number\), "
                                             r"about [\d.]+ TiB of memory; .* is available"):
        from_urdf(path, "l3000")
    assert time.perf_counter() - start < 5.0
