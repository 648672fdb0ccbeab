"""Time as the stamps carry it: integer nanoseconds, converted to seconds in one way only,
so a time that crosses a topic gives the same float as the core loop computes."""


def seconds(nanoseconds: int) -> float:
    """t [s] from t [ns]."""
    return nanoseconds / 1e9


def nanoseconds(sec: int, nanosec: int) -> int:
    """t [ns] from a builtin_interfaces/Time's fields."""
    return sec * 1_000_000_000 + nanosec
