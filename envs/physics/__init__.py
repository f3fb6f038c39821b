"""The aircraft and its physics: airframes, aerodynamics (compiled: :mod:`.native_aero`), the
MuJoCo model (:mod:`.model`), one aircraft stepped (:mod:`.sim`) and many (:mod:`.fleet`)."""
