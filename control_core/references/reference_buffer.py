"""Reference samples kept by time, so a state at time t finds the reference for t."""

from __future__ import annotations

import bisect

from control_core.references.pose_reference import PoseReference


class ReferenceBuffer:
    """Samples of a reference stream keyed by their time [ns], oldest dropped past `capacity`."""

    def __init__(self, capacity: int = 10_000) -> None:
        self.capacity = capacity
        self._times: list[int] = []
        self._samples: dict[int, PoseReference] = {}

    def __len__(self) -> int:
        return len(self._times)

    def add(self, time_ns: int, sample: PoseReference) -> None:
        if time_ns not in self._samples:
            bisect.insort(self._times, time_ns)
        self._samples[time_ns] = sample
        if len(self._times) > self.capacity:
            self.drop_before(self._times[len(self._times) - self.capacity])

    def exact(self, time_ns: int) -> PoseReference | None:
        """The sample stamped exactly at time_ns (lockstep), or None."""
        return self._samples.get(time_ns)

    def latest_at(self, time_ns: int) -> PoseReference | None:
        """The newest sample not after time_ns; if all are later, the earliest one."""
        if not self._times:
            return None
        index = bisect.bisect_right(self._times, time_ns) - 1
        return self._samples[self._times[max(index, 0)]]

    def drop_older_than_latest_at(self, time_ns: int) -> None:
        """Forget the samples older than the one `latest_at(time_ns)` gives (it stays usable)."""
        index = bisect.bisect_right(self._times, time_ns) - 1
        if index > 0:
            self.drop_before(self._times[index])

    def drop_before(self, time_ns: int) -> None:
        """Forget the samples older than time_ns."""
        cut = bisect.bisect_left(self._times, time_ns)
        for old in self._times[:cut]:
            del self._samples[old]
        del self._times[:cut]

    def clear(self) -> None:
        self._times.clear()
        self._samples.clear()
