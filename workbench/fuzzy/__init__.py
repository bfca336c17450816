"""Mamdani fuzzy rule bases: TOML definitions, scikit-fuzzy systems, a verified fast evaluator.

Pipeline (STYLE.md: definition → built → result): :mod:`~workbench.fuzzy.definition` loads and
validates a rule file into immutable plain data; :mod:`~workbench.fuzzy.checks` finds semantic
problems; :mod:`~workbench.fuzzy.build` makes scikit-fuzzy ``ControlSystem`` objects once per
run; :mod:`~workbench.fuzzy.fast` compiles the same definition into a fast evaluator verified
against scikit-fuzzy. scikit-fuzzy is imported only inside this package.
"""
