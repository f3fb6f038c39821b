"""Seeing a flight: Rerun recordings (:mod:`.recording`), off-screen rendering (:mod:`.render`) and
video (:mod:`.video`). The viewers draw what the simulator and the task describe."""
