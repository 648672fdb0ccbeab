"""A single-threaded rclpy Executor that waits on one rcl wait set and calls the callbacks directly.

rclpy's SingleThreadedExecutor rebuilds its entity lists and a new wait set on every turn and
runs each callback as a Task through a generator; EventsExecutor (C++) takes one event at a
time. This executor keeps, per set of entities (a "plan", rebuilt when a node adds or
destroys one), the handles to wait on and three wait sets, because refilling a wait set
costs ~0.6 us per entity per turn here and a node has ~40 entities, most of them cold:
- hot: the subscriptions that took a message within EVENT_PERIOD (raw and message, rclpy's
  own /clock subscription of use_sim_time included), the ROS-time timers (rcl wakes a wait on
  a sim-time jump through the timer's guard condition) and the wall-clock timers of period
  < SLOW_TIMER_PERIOD, clients, the nodes' guard conditions, the executor's guard (entity
  changes, tasks, context shutdown) and the signal guard condition (SIGINT, SIGTERM), and
  Waitables other than QoS event handlers (an action server);
- with services: every subscription and timer, plus the services (the parameter services
  and the type description service, 7 per node), waited on when SERVICE_PERIOD has passed
  since a turn last did;
- with events: all of the above plus the QoS event handlers (2-4 per publisher and
  subscription, each a Python Waitable: rclpy's default callbacks only log an incompatible
  QoS or type), waited on when EVENT_PERIOD has passed; such a turn also re-sorts the hot set.
A hot turn waits no longer than until the next turn with services is due, so in a busy loop
a service request, a slow timer or the first message on a quiet subscription waits at most
SERVICE_PERIOD; a loop that is idle for longer spends its waits in the fuller sets, where any
of them wakes it at once.

A turn: run the pending tasks (Futures' done callbacks, coroutines, an action server's
goals), refill the wait set (rcl_wait empties the entries that are not ready, so a wait set
cannot be waited on twice without refilling it: that is rcl's contract), wait, and for each
ready entity take its data and call its callback in this thread. An exception from a
callback leaves spin_once as it is (as with EventsExecutor and SingleThreadedExecutor); the
entities left untaken in that turn stay ready for the next one. Callback groups need no
bookkeeping: every callback runs to its end in the spinning thread before the next.

Entities are held "in use" (rclpy's Destroyable counting) while they are in the plan, so one
destroyed by a callback (a node turning use_sim_time off destroys its /clock subscription)
stays valid until the plan is rebuilt, which its node's wake() asks for at once.

Not the nodes' loop (ros_adapters/spinning.py keeps EventsExecutor): measured alternated
against it (benchmarks executor_loops and lockstep_graph, and the three lockstep processes),
it saved 5 % of CPU per step at the median, inside the run-to-run spread of this shared
machine, for the cost of a service request or a quiet subscription's first message waiting
up to SERVICE_PERIOD in a busy loop. It stays as the benchmarks' wait-set case, complete
enough to be swapped in by spin_nodes.
"""

from __future__ import annotations

import inspect
import math
import time
from collections.abc import Callable, Coroutine
from contextlib import ExitStack
from typing import Any

from rclpy.client import Client
from rclpy.clock_type import ClockType
from rclpy.context import Context
from rclpy.event_handler import EventHandler
from rclpy.exceptions import InvalidHandle
from rclpy.executors import Executor, ExternalShutdownException, TimeoutObject
from rclpy.guard_condition import GuardCondition
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.service import Service
from rclpy.subscription import Subscription
from rclpy.task import Future, Task
from rclpy.timer import Timer
from rclpy.waitable import NumberOfEntities, Waitable

#: How often [s] a busy loop also waits on the services: the most a parameter request waits
#: while the node is busy (an idle node answers at once).
SERVICE_PERIOD = 0.01
#: How often [s] a busy loop also waits on the QoS event handlers; also how long a subscription
#: must take nothing to leave the hot wait set.
EVENT_PERIOD = 1.0
#: Wall-clock timers of at least this period [s] (diagnostics, resends) wait in the wait sets
#: with the services: they fire at most SERVICE_PERIOD late.
SLOW_TIMER_PERIOD = 0.1
HOT, WITH_SERVICES, WITH_EVENTS = 0, 1, 2  # the wait sets of a plan, by what they hold


class _Plan:
    """The entities of the executor's nodes, held in use, and the three wait sets to wait on them."""

    def __init__(self, nodes: list[Node], guards: list[GuardCondition], context: Context) -> None:
        self.stack = ExitStack()
        self.subscriptions: dict[int, Subscription] = {}
        self.timers: dict[int, Timer] = {}
        self.clients: dict[int, Client] = {}
        self.services: dict[int, Service] = {}
        self.node_guards: dict[int, GuardCondition] = {}
        self.guard_handles: list[Any] = []
        self.hot_waitables: list[Waitable] = []
        self.event_handlers: list[Waitable] = []
        for node in nodes:
            for subscription in node.subscriptions:
                self._hold(self.subscriptions, subscription)
            for timer in node.timers:
                self._hold(self.timers, timer)
            for client in node.clients:
                self._hold(self.clients, client)
            for service in node.services:
                self._hold(self.services, service)
            for guard in node.guards:
                self._hold(self.node_guards, guard)
            for waitable in node.waitables:
                try:
                    self.stack.enter_context(waitable)
                except InvalidHandle:
                    continue
                (self.event_handlers if isinstance(waitable, EventHandler) else self.hot_waitables).append(waitable)
        for guard in guards:  # the executor's own: wake-ups and signals, no callback
            self.stack.enter_context(guard.handle)
            self.guard_handles.append(guard.handle)
        self.guard_handles += [guard.handle for guard in self.node_guards.values()]
        # The subscriptions and timers the hot wait set leaves out (see sort_hot)
        self.quiet: set[int] = set()
        self.slow_timers: set[int] = set()
        self.last_taken = dict.fromkeys(self.subscriptions, -math.inf)  # [s] per subscription; never: quiet
        self.wait_sets = [self._wait_set(tier, context) for tier in (HOT, WITH_SERVICES, WITH_EVENTS)]
        self.adds = [self._adds(wait_set, tier) for tier, wait_set in enumerate(self.wait_sets)]

    def _hold(self, table: dict[int, Any], entity: Any) -> None:
        try:
            self.stack.enter_context(entity.handle)
        except InvalidHandle:  # destroyed since the node listed it
            return
        table[entity.handle.pointer] = entity

    def _wait_set(self, tier: int, context: Context) -> Any:
        count = NumberOfEntities(
            len(self.subscriptions),
            len(self.guard_handles),
            len(self.timers),
            len(self.clients),
            len(self.services) if tier >= WITH_SERVICES else 0,
        )
        for waitable in self.hot_waitables + (self.event_handlers if tier == WITH_EVENTS else []):
            count += waitable.get_num_entities()
        with context.handle:
            return _rclpy.WaitSet(
                count.num_subscriptions,
                count.num_guard_conditions,
                count.num_timers,
                count.num_clients,
                count.num_services,
                count.num_events,
                context.handle,
            )

    def _adds(self, wait_set: Any, tier: int) -> list[tuple[Callable[[Any], Any], Any]]:
        """The calls that fill `wait_set` for a turn: (add, argument), bound once per plan (and per sort_hot)."""
        hot = tier == HOT
        adds: list[tuple[Callable[[Any], Any], Any]] = []
        adds += [
            (wait_set.add_subscription, entity.handle)
            for pointer, entity in self.subscriptions.items()
            if not (hot and pointer in self.quiet)
        ]
        adds += [
            (wait_set.add_timer, entity.handle)
            for pointer, entity in self.timers.items()
            if not (hot and pointer in self.slow_timers)
        ]
        adds += [(wait_set.add_client, entity.handle) for entity in self.clients.values()]
        adds += [(wait_set.add_guard_condition, handle) for handle in self.guard_handles]
        adds += [(waitable.add_to_wait_set, wait_set) for waitable in self.hot_waitables]
        if tier >= WITH_SERVICES:
            adds += [(wait_set.add_service, entity.handle) for entity in self.services.values()]
        if tier == WITH_EVENTS:
            adds += [(waitable.add_to_wait_set, wait_set) for waitable in self.event_handlers]
        return adds

    def sort_hot(self, now: float) -> None:
        """Leave out of the hot wait set the subscriptions that took nothing for EVENT_PERIOD and
        the wall-clock timers of period >= SLOW_TIMER_PERIOD: the other wait sets still hold them,
        so they wait at most SERVICE_PERIOD in a busy loop (see heard)."""
        self.quiet = {pointer for pointer, last in self.last_taken.items() if now - last > EVENT_PERIOD}
        self.slow_timers = {
            pointer
            for pointer, timer in self.timers.items()
            if timer.clock.clock_type != ClockType.ROS_TIME and timer.timer_period_ns >= SLOW_TIMER_PERIOD * 1e9
        }
        self.adds[HOT] = self._adds(self.wait_sets[HOT], HOT)

    def heard(self, pointer: int, now: float) -> None:
        """A quiet subscription took a message: back into the hot wait set."""
        self.quiet.discard(pointer)
        self.adds[HOT] = self._adds(self.wait_sets[HOT], HOT)

    def fill(self, tier: int) -> Any:
        """The wait set of `tier` for this turn, refilled with its entities."""
        wait_set = self.wait_sets[tier]
        wait_set.clear_entities()
        for add, argument in self.adds[tier]:
            add(argument)
        return wait_set

    def release(self) -> None:
        """Empty the wait sets and let go of the entities (a destroyed one is finalized now)."""
        for wait_set in self.wait_sets:
            wait_set.clear_entities()
            wait_set.destroy_when_not_in_use()
        self.stack.close()


class WaitSetExecutor(Executor):
    """Runs every callback in the thread that spins it, from one wait set per turn (see the module)."""

    def __init__(self, *, context: Context | None = None) -> None:
        super().__init__(context=context)
        self._plan: _Plan | None = None
        self._entities_changed = True
        # time.monotonic() [s] from which a turn waits on the services / the events again
        self._services_due = self._events_due = 0.0

    # Entities ------------------------------------------------------------------------
    def wake(self) -> None:
        """Rebuild the plan before the next wait: a node created or destroyed an entity (or a task is due)."""
        self._entities_changed = True
        super().wake()

    def add_node(self, node: Node) -> bool:
        added = super().add_node(node)
        self._entities_changed |= added
        return added

    def remove_node(self, node: Node) -> None:
        """Stop spinning `node` and let go of its entities now: the caller may destroy it next."""
        super().remove_node(node)
        self._entities_changed = True
        if self._plan is not None:
            self._plan.release()
            self._plan = None

    def _current_plan(self) -> _Plan:
        if self._entities_changed or self._plan is None:
            self._entities_changed = False
            if self._plan is not None:
                self._plan.release()
            self._plan = _Plan(self.get_nodes(), [self._guard, self._sigint_gc], self._context)
        return self._plan

    def shutdown(self, timeout_sec: float | None = None) -> bool:
        if self._plan is not None:
            self._plan.release()
            self._plan = None
        return super().shutdown(timeout_sec)

    # Spinning ------------------------------------------------------------------------
    def spin_once(self, timeout_sec: float | None = None) -> None:
        """Run the due tasks, wait up to `timeout_sec` (None or negative: no limit) and call what is ready."""
        if self._is_shutdown:
            return
        if self._tasks:
            self._run_tasks()
        plan = self._current_plan()
        now = time.monotonic()
        timeout = -1.0 if timeout_sec is None or timeout_sec < 0 else timeout_sec
        if now >= self._events_due:
            tier = WITH_EVENTS
            plan.sort_hot(now)
            self._events_due = now + EVENT_PERIOD
            self._services_due = now + SERVICE_PERIOD
        else:
            if now >= self._services_due:
                tier = WITH_SERVICES
                self._services_due = now + SERVICE_PERIOD
                due = self._events_due
            else:
                tier = HOT
                due = self._services_due
            if timeout < 0 or timeout > due - now:
                timeout = due - now  # wake in time to wait on the entities left out
        wait_set = plan.fill(tier)
        wait_set.wait(-1 if timeout < 0 else int(timeout * 1e9))
        if self._is_shutdown:
            return
        # A shutdown of the context triggers the executor's guard (Executor registers wake() for it).
        if wait_set.get_ready_entities("guard_condition") and not self._context.ok():
            raise ExternalShutdownException()
        self._dispatch(plan, wait_set, tier, now)

    def spin_once_until_future_complete(self, future: Future, timeout_sec: float | TimeoutObject | None = None) -> None:
        """One turn unless `future` is done (it is checked after every turn by spin_until_future_complete)."""
        if isinstance(timeout_sec, TimeoutObject):
            timeout_sec = timeout_sec.timeout
        if not future.done():
            self.spin_once(timeout_sec)

    def _dispatch(self, plan: _Plan, wait_set: Any, tier: int, now: float) -> None:
        """Take and call every ready entity; stop at an entity change (its entries may be gone)."""
        if plan.node_guards:
            for pointer in wait_set.get_ready_entities("guard_condition"):
                guard = plan.node_guards.get(pointer)
                if guard is not None and guard.callback is not None:
                    self._call(guard.callback)
                    if self._entities_changed:
                        return
        if plan.timers:
            for pointer in wait_set.get_ready_entities("timer"):
                timer = plan.timers.get(pointer)
                if timer is None:
                    continue
                handle = timer.handle
                if handle.is_timer_ready():  # rcl reports a cancelled timer ready once more
                    handle.call_timer()
                    self._call(timer.callback)
                    if self._entities_changed:
                        return
        # Pointers not in the plan's tables belong to a Waitable's own entities (an action
        # server's services, an action client's subscriptions): it reads them in is_ready.
        for pointer in wait_set.get_ready_entities("subscription"):
            subscription = plan.subscriptions.get(pointer)
            if subscription is None:
                continue
            plan.last_taken[pointer] = now
            if pointer in plan.quiet:
                plan.heard(pointer, now)
            taken = subscription.handle.take_message(subscription.msg_type, subscription.raw)
            if taken is not None:
                if subscription._callback_type is Subscription.CallbackType.MessageOnly:
                    self._call(subscription.callback, taken[0])
                else:
                    self._call(subscription.callback, *taken)
                if self._entities_changed:
                    return
        if plan.clients:
            for pointer in wait_set.get_ready_entities("client"):
                if pointer in plan.clients:
                    self._answer_client(plan.clients[pointer])
        for waitable in plan.hot_waitables:
            if waitable.is_ready(wait_set):
                self._execute_waitable(waitable)
                if self._entities_changed:
                    return
        if tier >= WITH_SERVICES and plan.services:
            for pointer in wait_set.get_ready_entities("service"):
                if pointer not in plan.services:
                    continue
                self._serve(plan.services[pointer])
                if self._entities_changed:
                    return
        if tier == WITH_EVENTS:
            for waitable in plan.event_handlers:
                if waitable.is_ready(wait_set):
                    self._execute_waitable(waitable)
                    if self._entities_changed:
                        return

    def _call(self, callback: Any, *arguments: Any) -> None:
        """Call a callback; a coroutine callback runs on as a task."""
        result = callback(*arguments)
        if result is not None and inspect.iscoroutine(result):
            self._start_task(result)

    def _serve(self, service: Service) -> None:
        request, header = service.handle.service_take_request(service.srv_type.Request)
        if header is None:
            return
        response = service.callback(request, service.srv_type.Response())
        if inspect.iscoroutine(response):
            self._start_task(self._respond_later(service, response, header))
        else:
            service.send_response(response, header)

    @staticmethod
    async def _respond_later(service: Service, response: Coroutine, header: Any) -> None:
        service.send_response(await response, header)

    def _answer_client(self, client: Client) -> None:
        header, response = client.handle.take_response(client.srv_type.Response)
        if header is None:
            return
        try:
            future = client.get_pending_request(header.request_id.sequence_number)
        except KeyError:  # the request was cancelled
            return
        future._set_executor(self)
        future.set_result(response)

    def _execute_waitable(self, waitable: Waitable) -> None:
        data = waitable.take_data()
        for future in waitable._futures:  # as Executor._take_waitable: their done callbacks run here
            future._set_executor(self)
        self._start_task(waitable.execute(data))

    def _start_task(self, coroutine: Coroutine) -> None:
        """Run a coroutine up to its first wait; keep it as a task if it is not finished."""
        task = Task(coroutine, executor=self)
        task()
        if not task.done():
            with self._tasks_lock:
                self._tasks.append((task, None, None))
        elif task.exception() is not None:
            raise task.exception()

    def _run_tasks(self) -> None:
        """Resume every pending task once (Futures' done callbacks, waiting coroutines); raise a failed one's error."""
        with self._tasks_lock:
            tasks = [task for task, _, _ in self._tasks]
        failed = None
        for task in tasks:
            if not task.executing() and not task.done():
                task()
                if task.done() and task.exception() is not None and failed is None:
                    failed = task.exception()
        with self._tasks_lock:
            self._tasks = [entry for entry in self._tasks if not entry[0].done()]
        if failed is not None:
            raise failed
