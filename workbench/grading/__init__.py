"""Classroom exercises graded automatically (``workbench grade``) and rule-base diffs (``workbench diff``).

- :mod:`workbench.exercise` — the ``exercise.toml`` definition (scenarios, constraints, rubric);
  :mod:`workbench.exercise_points` its point items (free exercises, graded at evaluation points);
- :mod:`workbench.grading.submission` — finding and reading submissions as data, constraints;
- :mod:`workbench.grading.measures` — what a rubric item can measure on a run;
- :mod:`workbench.grading.rubric` — scoring one submission, item by item (:mod:`~workbench.grading.lines`
  what an item's result holds; :mod:`~workbench.grading.points` the point items);
- :mod:`workbench.grading.grade` — grading a class through the sweep engine;
- :mod:`workbench.grading.feedback` — feedback pages, the class CSV and leaderboard;
- :mod:`workbench.grading.output` — the output folder, written all at once, ``grade.json``;
- :mod:`workbench.grading.diff` — what changed between two rule bases.
"""
