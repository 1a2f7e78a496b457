"""Small URDF documents for the issue-16 tests of a model that must be the file's.

Shared by tests/test_urdf_model_check.py and the bad-input rows of
tests/test_bad_input.py; nothing here imports Pinocchio.
"""

from pathlib import Path

LIMIT = '<limit lower="-1" upper="1" effort="10" velocity="1"/>'


def inertial(mass: str = "1.0", x: str = "0.3") -> str:
    """An ``<inertial>`` with the ``<mass value>`` given as text, off the joint axis by ``x`` m."""
    return (f'<inertial><origin xyz="{x} 0 0"/><mass value="{mass}"/>'
            '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>')


def joint(name: str, parent: str, child: str, axis: str = "0 0 1", kind: str = "revolute") -> str:
    limit = LIMIT if kind != "fixed" else ""
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="0.5 0 0"/><axis xyz="{axis}"/>{limit}</joint>')


def link(name: str, body: str = "") -> str:
    return f'<link name="{name}">{body}</link>'


def robot(*elements: str, prolog: str = "") -> str:
    return f'<?xml version="1.0"?>\n{prolog}<robot name="arm">\n' + "\n".join(elements) + "\n</robot>\n"


#: A two-joint arm whose second joint is named through a DTD entity (``&jn;`` = "j2").
DTD_ENTITY = robot(link("base"), joint("j1", "base", "a"), link("a", inertial("2.0")),
                   joint("&jn;", "a", "b", axis="0 1 0"), link("b", inertial("1.0")),
                   prolog='<!DOCTYPE robot [ <!ENTITY jn "j2"> ]>\n')

#: An entity-expansion bomb ("billion laughs"): ten levels of ten copies.
ENTITY_BOMB = robot(link("&l9;"), prolog="<!DOCTYPE robot [\n<!ENTITY l0 \"lol\">\n" + "".join(
    f'<!ENTITY l{k} "{("&l" + str(k - 1) + ";") * 10}">\n' for k in range(1, 10)) + "]>\n")

#: Links b and c hang from each other beside the arm: one root, one parent per link, and a loop.
LOOP = robot(link("base"), joint("j1", "base", "a"), link("a", inertial()), link("b", inertial()),
             link("c", inertial()), joint("j2", "b", "c"), joint("j3", "c", "b"))


def one_joint(mass: str = "1.0", name: str = "j1") -> str:
    """One revolute joint carrying link ``a`` (mass as given) and, fixed to it, link ``t`` (2 kg)."""
    return robot(link("base", inertial("5.0")), joint(name, "base", "a"), link("a", inertial(mass)),
                 joint("t_fixed", "a", "t", kind="fixed"), link("t", inertial("2.0", x="0")))


def chain(n: int) -> str:
    """``n`` revolute joints ``j1``..``jn`` in a chain, links ``l0``..``ln`` of 1 kg (``l0`` massless)."""
    parts = [link("l0")]
    for k in range(1, n + 1):
        parts += [joint(f"j{k}", f"l{k - 1}", f"l{k}", axis=("0 0 1", "0 1 0")[k % 2]), link(f"l{k}", inertial())]
    return robot(*parts)


def write(folder: Path, name: str, text: str) -> Path:
    """``text`` written to ``folder/name``; returns the path."""
    path = Path(folder) / name
    path.write_text(text, encoding="utf-8")
    return path
