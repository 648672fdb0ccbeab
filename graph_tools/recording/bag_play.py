"""bag_play: publish a rosbag2 bag's messages (mcap or sqlite3, read with rosbags) with their timing.

Parameters as `ros2 bag play` has them: `bag`, `rate`, `loop`, `topics` (empty: all),
`start_offset` [s] and `clock` (publish /clock from the bag's time; a /clock the bag
recorded itself is then not replayed). The messages go out as the CDR bytes the bag holds,
on publishers of their own type that offer what the recorder saw offered (a latched topic
stays latched).

Timing: a wall-clock timer every `tick_period` seconds publishes every message whose bag
time has come, the bag's time running at `rate` times wall time from the first tick. The
progress shows as a bar on stderr (tqdm: bag seconds played of the bag's duration) when stderr
is a terminal, as `ros2 bag play` has, and else as a log line every `progress_period`
seconds (`progress_bar`: auto, on, off). At the end the player stops (`finished`; main()
exits) unless `loop`.

The command line takes `ros2 bag play`'s forms besides `--ros-args -p`:

    bag_play BAG [-r RATE] [-l] [--clock [HZ]] [--topics TOPIC ...] [--start-offset S]

BAG is `bag`, `-r` `rate`, `-l` `loop`, `--topics` `topics`, `--start-offset` `start_offset`;
`--clock` sets `clock`, and `clock_rate` to HZ when given (ros2 bag's default is 40 Hz, as
clock_rate's).

For tests the node can be stepped by hand instead (leave the timer out with `autoplay`
false): `play_until(t_ns)` publishes every message up to bag time t_ns, `publish_next(n)` the
next n messages, whatever their time. `bag_messages()` reads a bag as (topic, type, bytes, t).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import rclpy
from rclpy.publisher import Publisher
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosbags.interfaces import QosDurability, QosReliability
from rosgraph_msgs.msg import Clock
from tqdm import tqdm

from graph_tools.recording.bag_command_line import run_with_ros2_bag_forms
from graph_tools.recording.bag_record import message_class
from graph_tools.recording.bags import QUEUE_DEPTH, BagReadError, open_bag
from graph_tools.recording.parameters import BAG_PLAY, BAG_PLAY_PARAMETERS
from ros_adapters.messages import time_msg
from ros_adapters.node_support import ConfiguredNode

CLOCK_TOPIC = "/clock"


@dataclass(frozen=True)
class BagMessage:
    topic: str
    msgtype: str
    data: bytes  # CDR, as recorded
    time_ns: int  # the bag's timestamp


def bag_messages(path: str | Path, topics: Sequence[str] = (), start_ns: int | None = None) -> Iterator[BagMessage]:
    """The bag's messages in time order, of `topics` only if given (absolute names), from start_ns on.

    Raises BagReadError (one line) for a broken bag, when opening it or where its data breaks.
    """
    with open_bag(path) as reader:
        connections = [c for c in reader.connections if not topics or c.topic in topics]
        if not connections:
            return
        for connection, stamp, data in reader.messages(connections, start_ns):
            yield BagMessage(connection.topic, connection.msgtype, bytes(data), stamp)


def replay_qos(offered: Sequence[Any]) -> QoSProfile:
    """What to offer for a topic whose publishers offered `offered` (rosbags Qos) when recorded."""
    latched = bool(offered) and all(q.durability == QosDurability.TRANSIENT_LOCAL for q in offered)
    best_effort = any(q.reliability == QosReliability.BEST_EFFORT for q in offered)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=max((q.depth for q in offered), default=1) if latched else QUEUE_DEPTH,
        reliability=ReliabilityPolicy.BEST_EFFORT if best_effort else ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


class BagPlayer(ConfiguredNode):
    #: run_node reports these in one line and exits 2: the bag broke part way through.
    fatal_errors = (BagReadError,)

    def __init__(self, **kwargs: Any) -> None:
        self.iterator: Iterator[BagMessage] | None = None
        self.bar: tqdm | None = None
        super().__init__("bag_play", BAG_PLAY_PARAMETERS, **kwargs)
        values = self.parameter_values
        self.path = Path(values["bag"])
        with open_bag(self.path) as reader:
            connections = list(reader.connections)
            self.start_ns, self.end_ns = reader.start_time, reader.end_time
        wanted = {self.resolve_topic_name(t) for t in values["topics"]}
        self.clock_publisher: Publisher | None = None
        if values["clock"]:
            wanted.discard(CLOCK_TOPIC)
            self.clock_publisher = self.create_publisher(Clock, CLOCK_TOPIC, 10)
        self.publishers_by_topic: dict[str, Publisher] = {}
        self.total = 0
        for connection in connections:
            if values["topics"] and connection.topic not in wanted:
                continue
            if values["clock"] and connection.topic == CLOCK_TOPIC:
                continue
            if connection.topic in self.publishers_by_topic:
                self.total += connection.msgcount
                continue
            try:
                cls = message_class(connection.msgtype)
            except (ImportError, AttributeError, ValueError) as error:
                self.get_logger().warning(f"{connection.topic}: cannot import {connection.msgtype} ({error}); skipped")
                continue
            qos = replay_qos(getattr(connection.ext, "offered_qos_profiles", []))
            self.publishers_by_topic[connection.topic] = self.create_publisher(cls, connection.topic, qos)
            self.total += connection.msgcount
        missing = wanted - set(self.publishers_by_topic)
        if missing:
            self.get_logger().warning(f"not in the bag (or not playable): {sorted(missing)}")
        self.origin_ns = self.start_ns + round(values["start_offset"] * 1e9)
        self.published = 0
        self.loops = 0
        self.finished = False
        self.last_clock_ns: int | None = None
        self._restart()
        self.wall_start: float | None = None
        self.last_progress = self.last_clock_wall = time.monotonic()
        self.timer = None
        if values["autoplay"] and (
            values["progress_bar"] == "on" or (values["progress_bar"] == "auto" and sys.stderr.isatty())
        ):
            self.bar = tqdm(
                total=self.duration,
                unit="s",
                bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s of the bag [{elapsed}<{remaining}]",
                file=sys.stderr,
            )
        if values["autoplay"]:
            self.timer = self.create_timer(values["tick_period"], self.tick, clock=rclpy.clock.Clock())
        self.get_logger().info(
            f"playing {self.path}: {self.total} messages on {sorted(self.publishers_by_topic)}, "
            f"{(self.end_ns - self.origin_ns) / 1e9:.3f} s at rate {values['rate']}"
            + (", publishing /clock" if self.clock_publisher else "")
        )

    def configure(self, values: dict[str, Any]) -> None:
        if self.iterator is not None:
            return  # read-only parameters
        if not values["bag"]:
            raise ValueError("bag is empty: give the path of a bag")
        if not Path(values["bag"]).exists():
            raise ValueError(f"bag {values['bag']} does not exist")

    def _restart(self) -> None:
        if self.iterator is not None:
            self.iterator.close()
        topics = sorted(self.publishers_by_topic)
        self.iterator = bag_messages(self.path, topics, self.origin_ns) if topics else iter(())
        self.next_message: BagMessage | None = next(self.iterator, None)
        self.last_clock_ns = None

    # Stepping ---------------------------------------------------------------------------
    def _publish(self, message: BagMessage) -> None:
        self.publish_clock(message.time_ns)
        self.publishers_by_topic[message.topic].publish(message.data)
        self.published += 1
        self.next_message = next(self.iterator, None)

    def publish_clock(self, time_ns: int) -> None:
        """/clock at time_ns (never back, but after a loop)."""
        if self.clock_publisher is None or (self.last_clock_ns is not None and time_ns <= self.last_clock_ns):
            return
        self.clock_publisher.publish(Clock(clock=time_msg(time_ns)))
        self.last_clock_ns = time_ns

    def play_until(self, time_ns: int) -> list[BagMessage]:
        """Publish every message not yet published with bag time <= time_ns; those messages."""
        played = self._play_due(time_ns)
        self.publish_clock(min(time_ns, self.end_ns))
        return played

    def publish_next(self, count: int = 1) -> list[BagMessage]:
        """Publish the next `count` messages (fewer at the end), whatever their time; those messages."""
        played = []
        while self.next_message is not None and len(played) < count:
            played.append(self.next_message)
            self._publish(self.next_message)
        return played

    @property
    def at_end(self) -> bool:
        return self.next_message is None

    @property
    def progress(self) -> float:
        """The fraction of the bag's time (from the offset) played."""
        if self.at_end:
            return 1.0
        span = self.end_ns - self.origin_ns
        return 0.0 if span <= 0 else max(0.0, (self.next_message.time_ns - self.origin_ns) / span)

    # Playing on the timer -------------------------------------------------------------------
    def tick(self) -> None:
        if self.finished:
            return
        now = time.monotonic()
        if self.wall_start is None:
            self.wall_start = now
        values = self.parameter_values
        target = self.origin_ns + round((now - self.wall_start) * values["rate"] * 1e9)
        self._play_due(target)
        if self.clock_publisher is not None and now - self.last_clock_wall >= 1.0 / values["clock_rate"]:
            self.last_clock_wall = now
            self.publish_clock(min(target, self.end_ns))
        if self.bar is not None:
            self.bar.update(self.played_seconds(target) - self.bar.n)
        elif now - self.last_progress >= values["progress_period"]:
            self.last_progress = now
            self.get_logger().info(self.progress_text())
        if self.at_end:
            if values["loop"]:
                self.loops += 1
                self.get_logger().info(f"end of the bag ({self.published} messages): playing it again")
                self._restart()
                self.wall_start = now
                if self.bar is not None:
                    self.bar.reset()
            else:
                self.finished = True
                self.timer.cancel()
                if self.bar is not None:
                    self.bar.update(self.duration - self.bar.n)
                    self.bar.close()
                self.get_logger().info(f"done: {self.published} messages in {now - self.wall_start:.3f} s")

    def _play_due(self, target: int) -> list[BagMessage]:
        """Publish every message not yet published with bag time <= target; those messages."""
        played = []
        while self.next_message is not None and self.next_message.time_ns <= target:
            played.append(self.next_message)
            self._publish(self.next_message)
        return played

    @property
    def duration(self) -> float:
        """The bag seconds to play, from the offset to the bag's end."""
        return max(0.0, (self.end_ns - self.origin_ns) / 1e9)

    def played_seconds(self, target_ns: int) -> float:
        """Bag seconds played when the bag's clock is at target_ns."""
        return min(max(0.0, (target_ns - self.origin_ns) / 1e9), self.duration)

    def progress_text(self) -> str:
        # the bag's counts are of whole topics: with a start offset, only what went out is known
        of = f" of {self.total}" if self.origin_ns <= self.start_ns and not self.loops else ""
        return f"{100.0 * self.progress:5.1f} % ({self.published}{of} messages published)"

    def destroy_node(self) -> None:
        if self.bar is not None:
            self.bar.close()
        if self.iterator is not None:
            self.iterator.close()
        super().destroy_node()


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: '{text}'") from None


def _positive(text: str) -> float:
    value = _number(text)
    if not value > 0.0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return value


def _not_negative(text: str) -> float:
    value = _number(text)
    if not value >= 0.0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text}")
    return value


def _play_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", nargs="?", help="the bag (its directory)")
    parser.add_argument("-r", "--rate", type=_positive, help="bag seconds per wall second")
    parser.add_argument("-l", "--loop", action="store_true", help="play again from the start at the end")
    parser.add_argument("--clock", type=_positive, nargs="?", const=0.0, metavar="HZ", help="publish /clock")
    parser.add_argument("--topics", nargs="+", metavar="TOPIC", help="topics to play")
    parser.add_argument("--start-offset", type=_not_negative, metavar="S", help="bag seconds to skip")


def _play_parameters(options: argparse.Namespace) -> dict[str, Any]:
    given = {
        "bag": options.bag,
        "rate": options.rate,
        "loop": True if options.loop else None,
        "topics": options.topics,
        "start_offset": options.start_offset,
    }
    parameters = {name: value for name, value in given.items() if value is not None}
    if options.clock is not None:  # --clock alone: const 0.0, clock_rate keeps its default
        parameters["clock"] = True
        if options.clock > 0.0:
            parameters["clock_rate"] = options.clock
    return parameters


def main(args: list[str] | None = None) -> int:
    """Play the bag; exit at its end (unless loop) or on SIGINT/SIGTERM; a bag that breaks part way exits 2."""
    return run_with_ros2_bag_forms(BagPlayer, args, BAG_PLAY, _play_options, _play_parameters)


if __name__ == "__main__":
    raise SystemExit(main())
