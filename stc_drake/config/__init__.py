"""The scenario: its dataclasses, YAML loading and the checks of values that need no robot
model. Imports no Drake system."""
