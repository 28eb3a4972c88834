"""Loading a scenario for `scripts/run_robot.py` and `scripts/run_controller.py`."""

import dataclasses
import math
from pathlib import Path

from pa10_drake.common.config_check import ConfigError
from pa10_drake.hardware.lcm_config import CheckLcmUrl
from pa10_drake.scenario.scenario import (
    BASELINES,
    LoadScenario,
    Scenario,
    ScenarioNames,
    ValidateScenario,
)


def LoadBoundaryScenario(scenario_file: str, scenario_name: str | None, scenario_text: str,
                         lcm_url: str | None, watchdog: float | None, *,
                         loopback: bool = False) -> tuple[Scenario, str]:
    """The scenario with the command line's --lcm-url and --watchdog on top; (scenario, name).

    Raises:
        ConfigError: naming the field or the option; memq:// is refused unless `loopback`
            (it is in-process only, and the robot and the controller are two processes), as
            is a scenario of the Fig 9 baseline device.
    """
    path = Path(scenario_file)
    if scenario_name is None and path.exists():
        names = ScenarioNames(path)
        scenario_name = names[0] if names else None
    scenario = LoadScenario(filename=path, scenario_name=scenario_name,
                            scenario_text=scenario_text)
    if isinstance(scenario.controller, BASELINES):
        raise ConfigError(f"controller: !{type(scenario.controller).__name__} is the Fig 9 "
                          "baseline device, not the PA10; choose a PA10 scenario")
    if lcm_url is not None:
        CheckLcmUrl("--lcm-url", lcm_url)
    if watchdog is not None and not (math.isfinite(watchdog) and watchdog > 0):
        raise ConfigError(f"--watchdog: {watchdog} must be a finite number of seconds > 0")
    try:
        hw = dataclasses.replace(
            scenario.hardware,
            lcm_url=scenario.hardware.lcm_url if lcm_url is None else lcm_url,
            watchdog_timeout=scenario.hardware.watchdog_timeout if watchdog is None
            else watchdog)
    except ConfigError as e:
        raise e.Within("hardware") from None
    if hw.lcm_url == "memq://" and not loopback:
        raise ConfigError("--lcm-url: memq:// reaches only the same process; the robot and the "
                          "controller are two (use udpm://<group>:<port>?ttl=0)")
    scenario = dataclasses.replace(scenario, hardware=hw)
    try:
        ValidateScenario(scenario)
    except ConfigError as e:
        if watchdog is not None and str(e).startswith("hardware.watchdog_timeout"):
            raise ConfigError(f"--watchdog: {e}") from None
        raise
    return scenario, scenario_name
