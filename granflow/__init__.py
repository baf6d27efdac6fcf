"""granflow: dense granular flow and size segregation in tumblers and silos."""
__version__ = "0.1.0"
