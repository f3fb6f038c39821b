"""Policies flying the envs: baseline controllers from the literature (:mod:`.pucci`,
:mod:`.casau`, :mod:`.consolini`), SB3 agents (:mod:`.sb3_policy`), all behind one interface
(:class:`.base.Policy`), by name (:mod:`.registry`), in batches (:mod:`.batch`), and the one
episode loop (:mod:`.rollout`)."""
