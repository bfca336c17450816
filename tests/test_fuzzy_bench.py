"""The fuzzy bench's generated 125-rule rule base is valid and builds in one pass (no timing asserted)."""

from __future__ import annotations

from workbench.bench.fuzzy import generated_rulebase
from workbench.fuzzy.checks import warnings_of
from workbench.fuzzy.skfuzzy import ordered_control_system, skfuzzy_rules


def test_generated_rulebase_has_125_rules_and_builds() -> None:
    rb = generated_rulebase()
    assert len(rb.rules) == 125 and len(rb.inputs) == 3 and rb.binding is None
    assert not [w for w in warnings_of(rb, "generated") if "coverage" in w.message]
    system = ordered_control_system(skfuzzy_rules(rb, "omega"))
    assert len(list(system.rules)) == 125
