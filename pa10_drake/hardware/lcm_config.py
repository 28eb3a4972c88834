"""`HardwareConfig`: the LCM boundary between a controller and the (simulated) PA10.

Its checks name fields relative to itself (`watchdog_timeout: …`); the scenario puts them in
place (`hardware.watchdog_timeout: …`).

The scenario's `hardware:` section. Rates are not here: the driver publishes status at the
encoder period (`robot.encoders.period`) and the controller sends a command at its own
(inner) period, as they run. The controller's clock is the robot's: it advances to each
status's stamp (`hardware/processes.py`), so the loop closes on the robot's time however fast the
simulated robot manages to run.
"""

import ipaddress
import re
from dataclasses import dataclass

from pa10_drake.common.config_check import CheckPositive, ConfigError

# DrakeLcm()'s (and LCM's) default URL; ttl=0: multicast that never leaves the host.
DEFAULT_LCM_URL = "udpm://239.255.76.67:7667?ttl=0"
_UDPM = re.compile(r"^udpm://(?P<group>[0-9.]+):(?P<port>[0-9]+)(\?[A-Za-z0-9_=&.]*)?$")


def CheckLcmUrl(name: str, url: str) -> None:
    """Raises ConfigError unless `url` is memq:// or udpm://<multicast group>:<port>[?...]."""
    if url == "memq://":
        return
    m = _UDPM.match(url)
    ok = m is not None and 0 < int(m["port"]) < 65536
    if ok:
        try:
            ok = ipaddress.ip_address(m["group"]).is_multicast
        except ValueError:
            ok = False
    if not ok:
        raise ConfigError(f"{name}: '{url}' is not udpm://<multicast group>:<port>[?ttl=0] "
                          f"(e.g. {DEFAULT_LCM_URL}) or memq://")


@dataclass
class HardwareConfig:
    """Channels and timeouts of the status/command boundary (docs/hardware.md)."""

    lcm_url: str = DEFAULT_LCM_URL  # LCM provider URL (memq://, udpm://group:port?ttl=0)
    status_channel: str = "PA10_STATUS"  # lcmt_pa10_status, driver → controller
    command_channel: str = "PA10_COMMAND"  # lcmt_pa10_command, controller → driver
    # [s] no fresh command for this long → the driver holds the gravity torque of its model
    # (STATUS_WATCHDOG_HOLD); no fresh status for this long → the controller stops.
    watchdog_timeout: float = 0.05
    # [s, wall clock] the controller waits this long for the first status before it starts,
    startup_timeout: float = 10.0
    # [s, wall clock] and stops when the status stream pauses this long during the run.
    status_timeout: float = 1.0
    # [s] a message is published this long after the sample or the controller update it
    # carries (their computation time), so it carries that update and not the previous one.
    publish_offset: float = 1e-5
    # the robot process's pace (Drake's target_realtime_rate): 1 is a real arm's; below 1 a
    # slow or loaded machine still gives the controller its period of wall time per tick.
    realtime_rate: float = 1.0

    def __post_init__(self):
        CheckLcmUrl("lcm_url", self.lcm_url)
        for name in ("status_channel", "command_channel"):
            if not getattr(self, name):
                raise ConfigError(f"{name}: must not be empty")
        if self.status_channel == self.command_channel:
            raise ConfigError(f"command_channel: '{self.command_channel}' is also "
                              "status_channel; use two channels")
        for name in ("watchdog_timeout", "startup_timeout", "status_timeout", "publish_offset",
                     "realtime_rate"):
            CheckPositive("", name, getattr(self, name))
