"""docs/parameters.md is the registry's, as firmware_py.service.param_reference writes it: a parameter
added, removed or redescribed without regenerating the page fails here."""


from repo import ROOT

from firmware_py.service.param_reference import reference
from firmware_py.service.param_registry import registry

PAGE = ROOT / "docs" / "parameters.md"


def test_the_parameter_reference_is_current():
    assert PAGE.read_text(encoding="utf-8") == reference(), \
        "docs/parameters.md is stale: python -m firmware_py.service.param_reference > docs/parameters.md"


def test_every_parameter_is_on_the_page():
    text = PAGE.read_text(encoding="utf-8")
    assert all(f"| `{d.name}` |" in text for d in registry())
