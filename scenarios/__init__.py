"""The shipped scenarios: YAML specs and the plain-XML sources of the SUMO networks (``sumo/<map>/``).

An importable package only so that the files install with simbench and are found with importlib.resources.
"""
