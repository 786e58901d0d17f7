"""The parts the scenarios are built from (docs/design.md, "Scenarios and parameters"): what a scenario runs.  Each
family's loop, parameters and run: chapter 2's three phases (:mod:`adp_phases`), chapter 4's tracking loop
(:mod:`tracking`) and social loop (:mod:`social_loop`), chapter 5's barrier-Lyapunov loop (:mod:`barrier_loop`)
and neural loop's parameters and region check (:mod:`neural_region`), the safety filters' loop
(:mod:`filter_loop`); and the pieces they share: the chapter-3 arm trial (:mod:`arm_trial`) and its identified
model (:mod:`trial_model`), the mobile robot's shared configuration, claims and checks (:mod:`mobile`), the
social reference of 4.2.3 (:mod:`social`), the velocity- and torque-commanded loops, the filters' checks, the gap
between two plants' runs (:mod:`plant_gap`) and the compile cache (:mod:`compiled`).  A part is no scenario: the
registry (:mod:`ricl.verify.scenarios`) lists none of them, and a part imports no scenario module.
"""
