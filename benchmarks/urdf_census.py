"""Which real URDF files cpptp loads: every URDF of example-robot-data, as it is.

Usage: python benchmarks/urdf_census.py [--verbose]

For each ``*.urdf`` under example-robot-data's ``robots`` folder (the package
the test extra installs), tries ``cpptp.robots.from_urdf(path, last link)``
with no overrides; a file refused for its ``<mimic>`` joints is tried again
with those joints locked at 0. Prints how many load, how many need the
mimic joints locked, and the refusals grouped by the first words of the
error (each error names the link, joint or limit). The figures of
docs/robots.md ("Real files") come from this script.
"""

from __future__ import annotations

import argparse
import collections
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

from cpptp.errors import CpptpValueError
from cpptp.robots import from_urdf


def robots_folder() -> Path:
    """example-robot-data's ``robots`` folder inside the installed cmeel prefix."""
    for entry in map(Path, sys.path):
        folder = entry / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if folder.is_dir():
            return folder
    raise SystemExit("example-robot-data is not installed (pip install -e '.[test]')")


def try_load(path: Path):
    """(outcome, message): 'loads', 'loads with mimic joints locked' or 'refused'."""
    root = ET.parse(path).getroot()
    links = [link.get("name") for link in root.iter("link")]
    tool = links[-1] if links else "base_link"   # no <link>: from_urdf says what the file lacks
    try:
        from_urdf(path, tool)
        return "loads", ""
    except CpptpValueError as exc:
        message = str(exc)
    mimic = [j.get("name") for j in root.iter("joint")
             if j.find("mimic") is not None and j.get("type") != "fixed"]
    if mimic and "mimic" in message:
        try:
            from_urdf(path, tool, locked_joints={name: 0.0 for name in mimic})
            return "loads with mimic joints locked", ""
        except CpptpValueError as exc:
            message = str(exc)
    return "refused", message


def kind(message: str) -> str:
    """A short class of a refusal, from the words of its message."""
    for pattern, label in (("has no joints|has no <link>", "no joint or no link"),
                           ("inertia|inertial|mass", "an inertial (or a joint that moves no mass)"),
                           ("effort|max_torque", "a zero effort"), ("lower position limit", "a joint range lower = upper")):
        if re.search(pattern, message, re.IGNORECASE):
            return label
    return "other"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--verbose", action="store_true", help="one line per file")
    args = ap.parse_args()
    files = sorted(robots_folder().rglob("*.urdf"))
    outcomes, refusals = collections.Counter(), collections.Counter()
    for path in files:
        outcome, message = try_load(path)
        outcomes[outcome] += 1
        if outcome == "refused":
            refusals[kind(message)] += 1
        if args.verbose:
            short = message.replace(f"path '{path}': ", "")
            print(f"{outcome:32} {path.relative_to(robots_folder())}  {short[:300]}")
    print(f"{len(files)} URDF files")
    for outcome, count in outcomes.most_common():
        print(f"  {count:3d} {outcome}")
    for label, count in refusals.most_common():
        print(f"        {count:3d} refused for {label}")


if __name__ == "__main__":
    main()
