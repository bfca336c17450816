"""The fuzzy bench's generated 125-rule rule base is valid and builds in one pass (no timing asserted)."""

from __future__ import annotations

from workbench.bench.fuzzy import generated_rulebase
from workbench.fuzzy.build import ordered_control_system, skfuzzy_rules
from workbench.fuzzy.checks import semantic_problems


def test_generated_rulebase_has_125_rules_and_builds() -> None:
    rb = generated_rulebase()
    assert len(rb.rules) == 125 and len(rb.inputs) == 3
    assert [p for p in semantic_problems(rb, "generated") if p.severity == "error"] == []
    system = ordered_control_system(skfuzzy_rules(rb, "omega"))
    assert len(list(system.rules)) == 125
