"""What a person sees of a run and how they steer it: the Meshcat scene, the framed camera,
the operator's sliders and buttons, and pictures of the pages.

    visualization.py   the scenario's `visualization:` section and the framed camera (NumPy)
    meshcat_scene.py   target frame, traced tool paths, force arrows, the view
    live_controls.py   LiveControls: the sliders as a source system; RunButtons (Pause/Stop)
    screenshots.py     headless-Chromium pictures of Meshcat pages

Systems and configs only: `simulation/diagram.py` wires them, the scenario configures them.
"""
