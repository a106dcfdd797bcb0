"""Robots: export evolved parameters for the iAnt, and the Arduino firmware
that consumes them (README, section "Robots").

Python modules: :mod:`~robots_firmware.export` (the four export formats),
:mod:`~robots_firmware.protocol` (the serial protocol's number formats and
CRC), :mod:`~robots_firmware.headers` (the firmware's generated C headers),
:mod:`~robots_firmware.link` (a pyserial link to the firmware),
:mod:`~robots_firmware.serial_decider` (host-in-the-loop decisions),
:mod:`~robots_firmware.testing` (the simavr harness, for tests),
:mod:`~robots_firmware.sizes` (flash and RAM use),
:mod:`~robots_firmware.server` (the iAnt server the robots talk to over TCP)
and :mod:`~robots_firmware.bridge` (the iPod's side of its protocol, and the
whole loop: firmware, bridge, server and simulated arena).
"""
