"""The world sections of a scenario.

``[water]`` (:mod:`.water`), ``[gait]``/``[contact]``/``[rig]`` (:mod:`.walking`),
``[plant]`` (:mod:`.plant`) and the plant mismatch (:mod:`.mismatch`), each listed in
:data:`uwrctl_pin.scenario.registry.SECTIONS`.
"""
