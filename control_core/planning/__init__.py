"""control_core/planning: collision checking against the world, sampling-based planning (OMPL)."""
