"""A plain install works (issue 17 item 11): every package is listed for the wheel and the
shipped parameter sets are package data found through importlib.resources.  (.ci/run builds
the wheel, installs it into a fresh environment and runs a small search from outside the
checkout.)"""

from __future__ import annotations

import sys
from importlib.resources import files
from pathlib import Path

from pbxmat.parameters import DEFAULT_PARAMETER_FILE, load_parameters, shipped_file

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
CONFIG = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]


def test_every_package_of_the_checkout_goes_into_the_wheel():
    found = {".".join(p.parent.relative_to(ROOT).parts) for top in ("pbxmat", "criteria")
             for p in (ROOT / top).rglob("__init__.py")}
    assert set(CONFIG["packages"]) == found | {"pbxmat.data"}
    assert CONFIG["package-dir"] == {"pbxmat.data": "data"}
    assert CONFIG["package-data"]["pbxmat.data"] == ["*.toml"]


def test_shipped_parameter_sets_are_package_resources():
    resource = files("pbxmat.data").joinpath("pbx_hmx95.toml")
    assert resource.is_file()
    assert DEFAULT_PARAMETER_FILE == shipped_file("pbx_hmx95.toml")
    for toml in (ROOT / "data").glob("*.toml"):  # every shipped set is found the same way
        # from a checkout its own data/, even when another checkout is installed in editable
        # mode (whose data/ the resource then names)
        assert shipped_file(toml.name) == toml
        assert files("pbxmat.data").joinpath(toml.name).is_file()
    assert load_parameters().path == DEFAULT_PARAMETER_FILE
