"""The controller diagram on a real robot's terms: an LCM status/command boundary.

As Drake's iiwa driver does for the KUKA arm, the robot side (a real PA10 driver, or the
simulated one of `sim_robot.py`) publishes an `lcmt_pa10_status` at the encoder rate and
applies the latest `lcmt_pa10_command`; the controller side (`controller_station.py`) runs
the references and the controller of a scenario against those messages. docs/hardware.md
has the message set, the rates, the measured latency and what a real driver must implement.

    lcm_config.py          HardwareConfig (the scenario's `hardware:`): URL, channels,
                           watchdog, start-up wait
    pa10_lcmtypes/         the messages (.lcm sources and the lcm-gen Python beside them)
    messages.py            import them from here (cheap clones for Drake's AbstractValue);
                           LatestMessage: the newest message of a channel, no Python handler
    driver.py              robot side: CommandReceiver (watchdog, hold), StatusSender
    client.py              controller side: StatusReceiver, CommandSender
    sim_robot.py           the simulated PA10 behind the boundary (truth robot + driver)
    controller_station.py  references + controller + safety + loggers behind the boundary
    processes.py           RunRobot, RunController, RunLoopback (both sides over memq://)
    cli.py                 the scripts' scenario loading (--lcm-url, --watchdog)
"""
