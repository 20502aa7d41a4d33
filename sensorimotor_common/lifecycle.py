"""Managed (lifecycle) learner nodes and the client that drives them, written once.

The learner nodes (``nav_htm``, ``docking``, ``arm_htm``) are ROS 2 managed nodes
(``rclpy.lifecycle``, the ``lifecycle_msgs`` services ``~/change_state``, ``~/get_state``,
``~/get_available_transitions`` and the ``~/transition_event`` topic):

``configure``
    reads the parameters, loads and checks the model (and compiles its kernels), creates the
    node's subscriptions, services, timers and prediction publishers.  A model that does not
    load fails the transition: the node logs one ERROR line naming the problem, its
    ``/diagnostics`` status turns ERROR with the same text, it stays unconfigured and alive, and
    no file is written.  The model parameters (``model_dir``, ``model_file``, ...) may be
    changed while the node is unconfigured, so a second ``configure`` can load another model.
``activate``
    creates the command publishers (``cmd_vel``, ``nao/grasp``, ``arm/muscle_command``) and
    starts taking inputs, publishing and commanding; logs the node's ``ready`` sentence.
``deactivate``
    stops the robot (a zero Twist; the arm: a hold, nothing commanded), waits until it is
    acknowledged, and removes the command publishers: a lockstep bridge then no longer waits
    for this node.  Inputs are ignored until the next ``activate``.
``cleanup``
    releases the model and everything ``configure`` made.
``shutdown``
    (from any state) deactivates and cleans up as needed; the process then exits with 0 and
    its summary line (half a second later, once the answer is out).

``autostart`` (default true) configures and activates the node in its constructor, which is
the plain start of one command: a model that does not load is then one FATAL line and exit 1
(:func:`sensorimotor_common.node_runner.run_node`).  With ``autostart:=false`` the node waits
unconfigured for a lifecycle manager: the graph runners
(:class:`~sensorimotor_common.process_graph.ProcessGraph` with ``NodeProcess(managed=True)``),
a launch file's lifecycle events, ``ros2 lifecycle set`` on ROS installs, or this package's
``lifecycle`` executable (:func:`main`), which stands in for ``ros2 lifecycle`` where ros2cli is
not installed::

    lifecycle nodes
    lifecycle get /arm_htm
    lifecycle set /arm_htm configure

A failed ``set`` prints the WARN/ERROR lines the node logged during the transition (read from
``/rosout``).
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass, field
import sys
import time
import traceback

from rcl_interfaces.msg import SetParametersResult
from rclpy.duration import Duration
from rclpy.exceptions import ParameterException
from rclpy.lifecycle import LifecycleNode, LifecyclePublisher, TransitionCallbackReturn
from rclpy.publisher import Publisher
from rclpy.service import Service
from rclpy.subscription import Subscription
from rclpy.timer import Timer

from sensorimotor_common.cli import entry_point
from sensorimotor_common.parameters import ParamSpec

SUCCESS = TransitionCallbackReturn.SUCCESS
FAILURE = TransitionCallbackReturn.FAILURE

AUTOSTART = ParamSpec('autostart', True, 'configure and activate at start (the plain start); '
                      'false: stay unconfigured until a lifecycle manager drives the '
                      'transitions (configure, activate, deactivate, cleanup, shutdown)')

# what a failed configure refuses with (anything else is a bug and shows its traceback)
REFUSALS = (ValueError, OSError, ParameterException)
# s a stop command may take to be acknowledged before the command publisher goes
STOP_ACK_TIMEOUT = 1.0
# s a finalized node stays up before its process ends (``ManagedNode.done``)
FINAL_LINGER = 0.5


class ManagedNode(LifecycleNode):
    """A learner node's lifecycle (see the module docstring); subclasses implement

    * ``_configure()``: read parameters, load the model, make entities with :meth:`own` /
      :meth:`own_lifecycle_publisher`; raise one of :data:`REFUSALS` with one line to refuse;
    * ``_activate() -> str``: make the command publishers (:meth:`own_command_publisher`),
      return the ready sentence;
    * ``_stop()``: the robot's stop command, sent while the command publishers still exist;
    * ``_release()``: drop the model (the entities :meth:`own` registered go by themselves).

    and call :meth:`start_lifecycle` at the end of their constructor.  ``UNCONFIGURED_ONLY``
    names parameters that may change only while the node is unconfigured.
    """

    UNCONFIGURED_ONLY: tuple[str, ...] = ()

    def __init__(self, node_name: str, **kwargs):
        self.active = False
        self.finalized = False
        self._finalized_at = None
        self.failure = ''             # the last refused transition's message
        self._owned = []              # entities configure made (destroyed at cleanup)
        self._commanders = []         # command publishers activate made
        self._autostarting = False
        self._exception = None        # an unexpected exception of a transition (autostart)
        super().__init__(node_name, **kwargs)
        from sensorimotor_common.diagnostics import NodeDiagnostics
        self.diagnostics = NodeDiagnostics(self)
        self.add_on_set_parameters_callback(self._guard_unconfigured_only)

    # --- what subclasses use --------------------------------------------------------------------
    @property
    def lifecycle_state(self) -> str:
        """'unconfigured', 'inactive', 'active', 'finalized' (or a transition state)."""
        return self._state_machine.current_state[1]

    def own(self, entity):
        """Register a subscription, service, timer or publisher made in ``_configure``."""
        self._owned.append(entity)
        return entity

    def own_lifecycle_publisher(self, msg_type, topic, qos, **kwargs):
        """A publisher that publishes only while the node is active (made in ``_configure``)."""
        return self.own(self.create_lifecycle_publisher(msg_type, topic, qos, **kwargs))

    def own_command_publisher(self, msg_type, topic, qos, **kwargs):
        """A command publisher made in ``_activate`` and removed at deactivation."""
        pub = self.create_publisher(msg_type, topic, qos, **kwargs)
        self._commanders.append(pub)
        return pub

    def start_lifecycle(self, autostart: bool) -> None:
        """Configure and activate now (``autostart``), or wait unconfigured.

        Raises ValueError with the refusal's one line when the autostart fails (the caller's
        one FATAL line), after destroying the node; an unexpected exception of a transition is
        raised as it was."""
        name = self.get_name()
        self._set_state_value()
        if not autostart:
            self.diagnostics.set_warning('unconfigured: waiting for the configure transition')
            self.get_logger().info(f'{name} unconfigured (autostart false): waiting for the '
                                   'configure transition')
            return
        self._autostarting = True
        try:
            for trigger in (self.trigger_configure, self.trigger_activate):
                if trigger() != SUCCESS:
                    exc = self._exception or ValueError(self.failure or f'{name} did not start')
                    self._exception = None
                    self.destroy_node()       # a node that refuses to start leaves nothing
                    raise exc
        finally:
            self._autostarting = False

    # --- the transitions ------------------------------------------------------------------------
    def on_configure(self, state):
        try:
            self._configure()
        except Exception as exc:  # noqa: BLE001 - a refusal leaves the node unconfigured
            return self._refuse('configure', exc)
        self.failure = ''
        self.diagnostics.set_error('')
        self.diagnostics.set_warning('inactive: configured, not processing')
        self._set_state_value('inactive')
        if not self._autostarting:
            self.get_logger().info('Configured: model loaded; waiting for activate.')
        return SUCCESS

    def on_activate(self, state):
        super().on_activate(state)            # enables the lifecycle publishers
        try:
            sentence = self._activate()
        except Exception as exc:  # noqa: BLE001
            self._drop_commanders()
            LifecycleNode.on_deactivate(self, state)      # disables them again
            return self._refuse('activate', exc)
        self.active = True
        self.diagnostics.set_warning('')
        self._set_state_value('active')
        self.get_logger().info(sentence)
        return SUCCESS

    def on_deactivate(self, state):
        self._deactivate()
        super().on_deactivate(state)
        self.diagnostics.set_warning('inactive: configured, not processing')
        self._set_state_value('inactive')
        self.get_logger().info('Deactivated: robot stopped, inputs ignored until activate.')
        return SUCCESS

    def on_cleanup(self, state):
        self._clean()
        self.diagnostics.set_warning('unconfigured: waiting for the configure transition')
        self._set_state_value('unconfigured')
        self.get_logger().info('Cleaned up: model released.')
        return SUCCESS

    @property
    def done(self) -> bool:
        """True ``FINAL_LINGER`` s after the node was finalized (its process may end: the
        shutdown's answer and last log lines have gone out by then)."""
        return self._finalized_at is not None and \
            time.monotonic() - self._finalized_at >= FINAL_LINGER

    def on_shutdown(self, state):
        if self.active:
            self._deactivate()
            super().on_deactivate(state)
        self._clean()
        self.finalized = True
        self._finalized_at = time.monotonic()
        self._set_state_value('finalized')
        self.get_logger().info('Shut down (finalized).')
        return SUCCESS

    def on_error(self, state):
        if self.active:
            self._deactivate()
        self._clean()
        self._set_state_value('unconfigured')
        return SUCCESS

    def destroy_node(self):
        """Destroy the node and its lifecycle state machine (which holds the node's handle:
        without it the node would outlive this call, its /rosout name still taken)."""
        result = super().destroy_node()
        try:
            self._state_machine.destroy_when_not_in_use()
        except Exception:  # noqa: BLE001 - already gone
            pass
        return result

    # --- internals ------------------------------------------------------------------------------
    def _refuse(self, transition: str, exc: Exception):
        if isinstance(exc, REFUSALS):
            text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        else:
            text = f'{type(exc).__name__}: {exc}'
            if self._autostarting:
                self._exception = exc
            else:
                self.get_logger().error(traceback.format_exc())
        self.failure = text
        if transition == 'configure':
            self._clean()
        self.diagnostics.set_error(f'{transition} failed: {text}')
        self._set_state_value('unconfigured' if transition == 'configure' else 'inactive')
        if not self._autostarting:
            self.get_logger().error(f'{transition.capitalize()} failed: {text}')
        return FAILURE

    def _deactivate(self):
        self.active = False
        try:
            self._stop()
        finally:
            for pub in self._commanders:
                pub.wait_for_all_acked(Duration(seconds=STOP_ACK_TIMEOUT))
            self._drop_commanders()

    def _drop_commanders(self):
        for pub in self._commanders:
            self.destroy_publisher(pub)
        self._commanders = []

    def _clean(self):
        try:
            self._release()
        finally:
            for entity in reversed(self._owned):
                if isinstance(entity, LifecyclePublisher):
                    self.destroy_lifecycle_publisher(entity)
                elif isinstance(entity, Publisher):
                    self.destroy_publisher(entity)
                elif isinstance(entity, Subscription):
                    self.destroy_subscription(entity)
                elif isinstance(entity, Service):
                    self.destroy_service(entity)
                elif isinstance(entity, Timer):
                    self.destroy_timer(entity)
            self._owned = []

    def _set_state_value(self, label: str | None = None):
        self.diagnostics.set_value('lifecycle state', label or self.lifecycle_state)

    def _guard_unconfigured_only(self, params):
        for param in params:
            if param.name in self.UNCONFIGURED_ONLY and self.lifecycle_state != 'unconfigured':
                return SetParametersResult(
                    successful=False, reason=f'{param.name} can change only while the node '
                    f'is unconfigured (now {self.lifecycle_state}; cleanup first)')
        return SetParametersResult(successful=True)

    # subclasses override these
    def _configure(self):
        raise NotImplementedError

    def _activate(self) -> str:
        return f'{self.get_name()} ready'

    def _stop(self):
        pass

    def _release(self):
        pass


def current_parameters(node, specs) -> dict:
    """``{name: value}`` of the parameters in force now, each checked against its spec
    (ValueError naming the parameter): what ``_configure`` reads."""
    values = {}
    for spec in specs:
        value = node.get_parameter(spec.name).value
        spec.check(value)
        values[spec.name] = value
    return values


# --- the client: what runners, tests and the ``lifecycle`` executable drive nodes with ----------
TRANSITIONS = ('configure', 'activate', 'deactivate', 'cleanup', 'shutdown')


@dataclass
class TransitionResult:
    """A transition asked of a node: did it succeed, the state after, what the node logged."""

    node: str
    transition: str
    success: bool
    state: str = ''
    messages: list = field(default_factory=list)   # the node's WARN/ERROR lines meanwhile


def qualified(name: str) -> str:
    """'arm_htm' -> '/arm_htm' (a node name as the lifecycle services are named from)."""
    return name if name.startswith('/') else '/' + name


def logger_name(node: str) -> str:
    """'/robot2/arm_htm' -> 'robot2.arm_htm' (the name its /rosout lines carry)."""
    return qualified(node).strip('/').replace('/', '.')


class LifecycleClient:
    """Calls the lifecycle services of managed nodes from its own rclpy Context."""

    def __init__(self, node_name: str = 'lifecycle_client', args=None):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile
        from rcl_interfaces.msg import Log
        self._rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context, args=args)
        self.node = rclpy.create_node(node_name, context=self.context,
                                      start_parameter_services=False)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._clients = {}
        self._logs = []
        self.node.create_subscription(Log, '/rosout', self._logs.append, QoSProfile(depth=1000))

    def close(self):
        """Destroy the node and shut the context down (safe to repeat)."""
        try:
            self.executor.shutdown()
            self.node.destroy_node()
        except Exception:  # noqa: BLE001 - the context may be gone already
            pass
        self._rclpy.try_shutdown(context=self.context)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _client(self, node: str, service: str, srv_type):
        key = (qualified(node), service)
        if key not in self._clients:
            self._clients[key] = self.node.create_client(srv_type, f'{key[0]}/{service}')
        return self._clients[key]

    def _call(self, client, request, timeout: float, alive=None):
        deadline = time.monotonic() + timeout
        while not client.service_is_ready():
            if time.monotonic() > deadline or (alive is not None and not alive()):
                return None
            self.executor.spin_once(timeout_sec=0.05)
        future = client.call_async(request)
        gone = None                   # when the server was last seen gone (its node ended)
        while not future.done():
            now = time.monotonic()
            gone = None if client.service_is_ready() else (gone or now)
            if now > deadline or (alive is not None and not alive()) or (
                    gone is not None and now - gone > 1.0):
                client.remove_pending_request(future)
                return None
            self.executor.spin_once(timeout_sec=0.05)
        return future.result()

    def wait(self, node: str, timeout: float, alive=None) -> bool:
        """True once ``node``'s lifecycle services are there (within ``timeout`` s, while
        ``alive()`` holds)."""
        from lifecycle_msgs.srv import ChangeState, GetState
        deadline = time.monotonic() + timeout
        clients = (self._client(node, 'change_state', ChangeState),
                   self._client(node, 'get_state', GetState))
        while not all(c.service_is_ready() for c in clients):
            if time.monotonic() > deadline or (alive is not None and not alive()):
                return False
            self.executor.spin_once(timeout_sec=0.05)
        return True

    def get_state(self, node: str, timeout: float = 10.0, alive=None) -> str:
        """The node's state label ('' when it does not answer)."""
        from lifecycle_msgs.srv import GetState
        result = self._call(self._client(node, 'get_state', GetState), GetState.Request(),
                            timeout, alive)
        return '' if result is None else result.current_state.label

    def available(self, node: str, timeout: float = 10.0) -> list[tuple[str, str]]:
        """(transition label, goal state label) of the transitions the node offers now."""
        from lifecycle_msgs.srv import GetAvailableTransitions
        result = self._call(self._client(node, 'get_available_transitions',
                                         GetAvailableTransitions),
                            GetAvailableTransitions.Request(), timeout)
        if result is None:
            return []
        return [(t.transition.label, t.goal_state.label) for t in result.available_transitions]

    def change_state(self, node: str, transition: str, timeout: float = 60.0,
                     alive=None) -> TransitionResult:
        """Ask ``node`` for ``transition`` (a label of :data:`TRANSITIONS`); wait for the
        answer (``timeout`` s, while ``alive()`` holds) and the state it leads to."""
        from lifecycle_msgs.srv import ChangeState
        if transition not in TRANSITIONS:
            raise ValueError(f'unknown transition {transition!r}; one of '
                             f'{", ".join(TRANSITIONS)}')
        start = time.time()
        request = ChangeState.Request()
        request.transition.label = transition
        result = self._call(self._client(node, 'change_state', ChangeState), request, timeout,
                            alive)
        success = bool(result is not None and result.success)
        if not success:                     # the node's reasons may still be on their way
            self.spin(0.3)
        state = self.get_state(node, timeout=5.0, alive=alive) if alive is None or alive() \
            else ''
        return TransitionResult(qualified(node), transition, success, state,
                                self.node_messages(node, since=start))

    def node_messages(self, node: str, since: float = 0.0, level: int = 30) -> list[str]:
        """The /rosout lines of ``node`` (and its child loggers) at ``level`` or above
        (30 = WARN) logged at or after ``since`` (s, system time)."""
        name = logger_name(node)
        out = []
        for log in self._logs:
            stamp = log.stamp.sec + log.stamp.nanosec * 1e-9
            if (log.name == name or log.name.startswith(name + '.')) and \
                    int(log.level) >= level and stamp >= since - 0.5:
                out.append(log.msg)
        return out

    def spin(self, seconds: float):
        """Serve the client's callbacks for ``seconds``."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.05)

    def managed_nodes(self, wait: float = 2.0, settle: float = 0.5,
                      limit: float = 10.0) -> list[str]:
        """Fully qualified names of the managed nodes in the graph: discovery for at least
        ``wait`` s, then until the list has not changed for ``settle`` s (at most ``limit``)."""
        start = time.monotonic()
        names, since = None, start
        while True:
            self.spin(0.1)
            now = sorted(service[:-len('/get_state')] or '/'
                         for service, types in self.node.get_service_names_and_types()
                         if service.endswith('/get_state')
                         and 'lifecycle_msgs/srv/GetState' in types)
            t = time.monotonic()
            if now != names:
                names, since = now, t
            if (t - start >= wait and t - since >= settle) or t - start >= limit:
                return names


# --- the ``lifecycle`` executable ---------------------------------------------------------------
STATE_IDS = {'unknown': 0, 'unconfigured': 1, 'inactive': 2, 'active': 3, 'finalized': 4}


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog='lifecycle', description="Drive the package's managed nodes (a stand-in for "
        "`ros2 lifecycle` where ros2cli is not installed).")
    sub = ap.add_subparsers(dest='verb', required=True)
    sub.add_parser('nodes', help='list the managed nodes in the graph')
    for verb, text in (('get', 'print the state of a node'),
                       ('list', 'list the transitions a node offers now')):
        p = sub.add_parser(verb, help=text)
        p.add_argument('node', help='node name, e.g. /arm_htm')
    p = sub.add_parser('set', help='trigger a transition')
    p.add_argument('node', help='node name, e.g. /arm_htm')
    p.add_argument('transition', choices=TRANSITIONS)
    p.add_argument('--timeout', type=float, default=300.0,
                   help='s to wait for the node and the transition (configure loads the model)')
    return ap


@entry_point('lifecycle', ros=True)
def main(argv=None) -> int:
    """Entry point (see the module docstring); exit 1 when the node or the transition fails."""
    args = _parser().parse_args(argv)
    with LifecycleClient('lifecycle_cli') as client:
        if args.verb == 'nodes':
            for name in client.managed_nodes():
                print(name)
            return 0
        timeout = getattr(args, 'timeout', 10.0)
        if not client.wait(args.node, timeout=min(timeout, 10.0)):
            print(f'Node {qualified(args.node)} not found (no lifecycle services)',
                  file=sys.stderr)
            return 1
        if args.verb == 'get':
            state = client.get_state(args.node)
            print(f'{state} [{STATE_IDS.get(state, 0)}]')
            return 0 if state else 1
        if args.verb == 'list':
            for label, goal in client.available(args.node):
                print(f'- {label} (to {goal})')
            return 0
        result = client.change_state(args.node, args.transition, timeout=timeout)
    if result.success:
        print(f'Transitioning successful: {result.state} [{STATE_IDS.get(result.state, 0)}]')
        return 0
    print(f'Transitioning failed: still {result.state or "unknown"} '
          f'[{STATE_IDS.get(result.state, 0)}]', file=sys.stderr)
    for line in result.messages:
        print(f'  {line}', file=sys.stderr)
    return 1


if __name__ == '__main__':
    sys.exit(main())
