"""Friction identified from an axis's own logs: logs read and checked
(:mod:`toolkit.identification.logs`), replayed through the axis's closed loop
(:mod:`toolkit.identification.search`), the friction fitted with its uncertainty
(:mod:`toolkit.identification.fit`; the Stribeck and LuGre laws,
:mod:`toolkit.identification.laws_fit`; the servo's loop corners,
:mod:`toolkit.identification.servo_fit`) and written as an axis file
(:mod:`toolkit.identification.writer`). ``dither identify`` is the command line of it.
"""

__all__: list[str] = []
