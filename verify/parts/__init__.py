"""The parts the scenarios are built from (docs/design.md, "Scenarios and parameters"): the chapter-3 arm trial
(:mod:`arm_trial`) and its identified model (:mod:`trial_model`), the mobile robot's shared configuration, claims and
checks (:mod:`mobile`), the social reference of 4.2.3 (:mod:`social`), the gap between two plants'
runs (:mod:`plant_gap`) and Theorem 5's region terms (:mod:`neural_region`).  A part is no scenario: the registry
(:mod:`ricl.verify.scenarios`) lists none of them, and figures, region checks and the gain check may import them.
"""
