"""pa10_drake: Drake simulation and control of the Mitsubishi PA10-7C (Vuong & Ang multi-rate OSC)."""
