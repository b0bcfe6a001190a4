"""simbench: closed-loop driving benchmark on highway-env and SUMO, with a DistillDrive reproduction."""

__version__ = "0.1.0"
