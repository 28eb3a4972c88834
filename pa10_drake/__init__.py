"""pa10_drake: Drake simulation and control of the Mitsubishi PA10-7C.

Reproduces the multi-rate operational space controller of Vuong & Ang.
"""
