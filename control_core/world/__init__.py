"""control_core/world: the static objects around the robot (description, coal geometry)."""
