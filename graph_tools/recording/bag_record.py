"""bag_record: record topics of the graph into a rosbag2 bag (mcap or sqlite3), with rosbags.

Each topic is subscribed to with `raw=True` once a publisher of it appears (the graph is
polled every `discovery_period` seconds of wall time, so topics that come up later are
picked up too) and its CDR bytes are written as they arrive, stamped with the receive time
on the node's clock (sim time with use_sim_time). The subscription follows the offered QoS,
as `ros2 bag record` does: transient local when every publisher offers it (so a latched
`robot_description` is recorded), best effort when some publisher is best effort. The
connection carries the Jazzy message definition and the publishers' offered QoS profiles.

`close()` writes the bag's metadata; `main()` calls it when SIGINT or SIGTERM ends the spin.

Losing at most a second to a crash: rosbags' mcap writer keeps messages in memory until its
chunk reaches 1 MiB and writes the schemas, the channels and metadata.yaml only in `close()`,
so a `kill -9` (or a crash) used to leave an empty .mcap. The recorder closes the pending
chunk and flushes the file every `flush_period` wall seconds (sqlite3: commits), so after a
kill -9 the bag directory holds every message but those of the last flush period, and no
metadata.yaml and no mcap summary or footer: rosbags cannot open it as it is. Recover it with

    bag_repair <broken bag> <new bag>

which reads every complete record of the .mcap (or the .db3) and writes a clean bag.

The command line takes `ros2 bag record`'s forms besides `--ros-args -p`:

    bag_record [-o DIR] [-s mcap|sqlite3] [-a | --all-topics | TOPIC ... | --topics TOPIC ...]

`-o` is `output`, `-s` `storage`, the topics `topics`, and `-a` (`all_topics`) records every
topic that appears, hidden ones (a name part starting with '_') left out, as ros2 bag does.
"""

from __future__ import annotations

import argparse
import datetime
import importlib
import sys
from pathlib import Path
from typing import Any

import rclpy
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.subscription import Subscription
from rclpy.topic_endpoint_info import TopicEndpointInfo
from rclpy.topic_or_service_is_hidden import topic_or_service_is_hidden
from rosbags.interfaces import Connection, Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import Writer, WriterError

from graph_tools.recording.bag_command_line import run_with_ros2_bag_forms
from graph_tools.recording.bags import QUEUE_DEPTH, STORAGE_PLUGINS, jazzy_typestore
from graph_tools.recording.parameters import BAG_RECORD, BAG_RECORD_PARAMETERS
from ros_adapters.node_support import OK, WARN, ConfiguredNode, Diagnostics


def message_class(type_name: str) -> type:
    """The rclpy message class of 'pkg/msg/Name'."""
    package, interface, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.{interface}"), name)


def _qos_time(duration: Any) -> QosTime:
    ns = duration.nanoseconds
    return QosTime(ns // 1_000_000_000, ns % 1_000_000_000)


def offered_qos(endpoint: TopicEndpointInfo) -> Qos:
    """A publisher's offered QoS in rosbags' form (what rosbag2 writes to the metadata)."""
    profile = endpoint.qos_profile

    def policy(enum: Any, value: Any) -> Any:
        return enum.__members__.get(value.name, enum.UNKNOWN)

    return Qos(
        history=policy(QosHistory, profile.history),
        depth=profile.depth,
        reliability=policy(QosReliability, profile.reliability),
        durability=policy(QosDurability, profile.durability),
        deadline=_qos_time(profile.deadline),
        lifespan=_qos_time(profile.lifespan),
        liveliness=policy(QosLiveliness, profile.liveliness),
        liveliness_lease_duration=_qos_time(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=profile.avoid_ros_namespace_conventions,
    )


def subscription_qos(publishers: list[TopicEndpointInfo]) -> QoSProfile:
    """A QoS that matches every publisher and gets what each offers (latched messages too)."""
    profiles = [endpoint.qos_profile for endpoint in publishers]
    latched = all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in profiles)
    reliable = all(p.reliability == ReliabilityPolicy.RELIABLE for p in profiles)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=QUEUE_DEPTH,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


class BagRecorder(ConfiguredNode):
    def __init__(self, **kwargs: Any) -> None:
        self.writer: Writer | None = None
        super().__init__("bag_record", BAG_RECORD_PARAMETERS, **kwargs)
        values = self.parameter_values
        self.typestore = jazzy_typestore()
        self.all_topics = values["all_topics"]
        self.wanted = set() if self.all_topics else {self.resolve_topic_name(topic) for topic in values["topics"]}
        self.connections: dict[str, Connection] = {}
        self.subscribed: dict[str, Subscription] = {}
        self.counts: dict[str, int] = {}
        self.skipped: dict[str, str] = {}  # topic: why it is not recorded
        self.path = Path(values["output"] or datetime.datetime.now().strftime("rosbag2_%Y_%m_%d-%H_%M_%S"))
        try:
            writer = Writer(self.path, version=9, storage_plugin=STORAGE_PLUGINS[values["storage"]])
            writer.open()
        except (WriterError, OSError) as error:
            raise ValueError(f"cannot create the bag {self.path}: {error}") from error
        self.writer = writer
        self.create_timer(values["discovery_period"], self.discover, clock=rclpy.clock.Clock())
        self.create_timer(values["flush_period"], self.flush, clock=rclpy.clock.Clock())
        self.diagnostics = Diagnostics(self, self.report)
        what = "every topic" if self.all_topics else sorted(self.wanted)
        self.get_logger().info(f"recording {what} into {self.path} ({values['storage']})")
        self.discover()

    def configure(self, values: dict[str, Any]) -> None:
        if self.writer is not None:
            return  # every parameter is read-only: nothing changes once recording
        output = values["output"]
        if output and Path(output).exists():
            raise ValueError(f"output {output} exists already; give a new bag directory")
        if not values["topics"] and not values["all_topics"]:
            raise ValueError("topics is empty: nothing to record")

    def discover(self) -> None:
        """Subscribe to every wanted topic that has a publisher now and no subscription yet."""
        if self.writer is None:
            return
        for topic, types in self.get_topic_names_and_types():
            if topic in self.connections or not self.records(topic):
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            if not publishers:
                continue  # only subscribers so far; the publisher's type is what counts
            self.subscribe(topic, types, publishers)

    def records(self, topic: str) -> bool:
        """Whether `topic` (a resolved name) is one to record."""
        if self.all_topics:
            return not topic_or_service_is_hidden(topic)
        return topic in self.wanted

    def subscribe(self, topic: str, types: list[str], publishers: list[TopicEndpointInfo]) -> None:
        type_name = types[0]
        if self.skipped.get(topic) == type_name:
            return  # refused before, and said so
        if len(types) > 1:
            self.get_logger().warning(f"{topic} has several types {types}; recording {type_name}")
        if type_name not in self.typestore.types:
            self.skipped[topic] = type_name
            self.get_logger().warning(f"{topic}: {type_name} is not a Jazzy type rosbags knows; not recorded")
            return
        try:
            cls = message_class(type_name)
        except (ImportError, AttributeError, ValueError) as error:
            self.skipped[topic] = type_name
            self.get_logger().warning(f"{topic}: cannot import {type_name} ({error}); not recorded")
            return
        offered = [offered_qos(endpoint) for endpoint in publishers if endpoint.topic_type == type_name]
        self.connections[topic] = self.writer.add_connection(
            topic, type_name, typestore=self.typestore, offered_qos_profiles=offered
        )
        self.counts[topic] = 0
        self.skipped.pop(topic, None)
        qos = subscription_qos(publishers)
        self.subscribed[topic] = self.create_subscription(
            cls, topic, lambda data, t=topic: self.write(t, data), qos, raw=True
        )
        self.get_logger().info(f"recording {topic} ({type_name}, {qos.durability.name.lower()})")

    def write(self, topic: str, data: bytes) -> None:
        if self.writer is None:
            return
        self.writer.write(self.connections[topic], self.get_clock().now().nanoseconds, data)
        self.counts[topic] += 1

    def flush(self) -> None:
        """Put every message written so far on the disk (the OS's), readable by bag_repair after a crash.

        mcap: closes rosbags' pending chunk (with its message indexes) once it holds a message
        and flushes the file; sqlite3: commits. Uses rosbags' storage objects (0.11.9).
        """
        storage = getattr(self.writer, "storage", None)
        if storage is None:
            return
        chunk = getattr(storage, "chunk", None)
        if chunk is not None and hasattr(storage, "close_chunk"):  # mcap
            if chunk.msgs:
                storage.close_chunk()
                storage.bio.flush()
        elif hasattr(storage, "conn"):  # sqlite3
            storage.conn.commit()

    def matched(self, topic: str) -> bool:
        """Whether `topic` is subscribed to and the subscription has matched a publisher."""
        subscription = self.subscribed.get(self.resolve_topic_name(topic))
        return subscription is not None and subscription.get_publisher_count() > 0

    def recorded(self, topic: str) -> int:
        """Messages written so far on `topic` (relative names are resolved)."""
        return self.counts.get(self.resolve_topic_name(topic), 0)

    def close(self) -> None:
        """Close the bag (metadata written); later messages are dropped. Safe to call twice."""
        writer, self.writer = self.writer, None
        if writer is not None:
            writer.close()
            text = f"closed {self.path}: {sum(self.counts.values())} messages on {len(self.counts)} topics"
            if self.context.ok():
                self.get_logger().info(text)
            else:  # after a signal: rosout is gone with the context
                print(f"[bag_record] {text}", file=sys.stderr)

    def destroy_node(self) -> None:
        self.close()
        super().destroy_node()

    def report(self) -> tuple[int, str, dict[str, Any]]:
        values: dict[str, Any] = {"bag": str(self.path), **{f"messages {t}": n for t, n in sorted(self.counts.items())}}
        if self.skipped:
            values["not_recorded"] = ", ".join(f"{t} ({why})" for t, why in sorted(self.skipped.items()))
        if self.writer is None:
            return WARN, "closed", values
        if self.all_topics:
            return OK, f"recording {len(self.connections)} topics (all)", values
        return OK, f"recording {len(self.connections)} of {len(self.wanted)} topics", values


def _record_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("-o", "--output", help="directory of the new bag")
    parser.add_argument("-s", "--storage", choices=("mcap", "sqlite3"), help="storage plugin")
    which = parser.add_mutually_exclusive_group()
    which.add_argument("-a", "--all", "--all-topics", dest="all_topics", action="store_true", help="every topic")
    which.add_argument("topics_positional", nargs="*", default=[], metavar="TOPIC", help="topics to record")
    which.add_argument("--topics", nargs="+", default=[], metavar="TOPIC", help="topics to record")


def _record_parameters(options: argparse.Namespace) -> dict[str, Any]:
    parameters: dict[str, Any] = {}
    if options.output is not None:
        parameters["output"] = options.output
    if options.storage is not None:
        parameters["storage"] = options.storage
    topics = options.topics_positional or options.topics
    if topics:
        parameters["topics"] = topics
    if options.all_topics:
        parameters["all_topics"] = True
    return parameters


def main(args: list[str] | None = None) -> int:
    """Record until SIGINT/SIGTERM; destroying the node closes the bag."""
    return run_with_ros2_bag_forms(BagRecorder, args, BAG_RECORD, _record_options, _record_parameters)


if __name__ == "__main__":
    raise SystemExit(main())
