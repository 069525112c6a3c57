"""ArduSub SITL in the loop: bulletrov as ArduPilot's JSON physics backend (``bulletrov sitl``,
docs/ardusub.md). :mod:`~bulletrov.sitl.protocol` (the packets) and :mod:`~bulletrov.sitl.servos` (PWM
to thruster commands) are pure; :mod:`~bulletrov.sitl.bridge` is the driver, :mod:`~bulletrov.sitl.ardusub`
starts the firmware, :mod:`~bulletrov.sitl.command` is the command."""
