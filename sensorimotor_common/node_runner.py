"""The ``main()`` of every node of the package, in the Jazzy form, written once.

    def main(args=None):
        return run_node(MyNode, 'my_node', args=args, until=lambda node: node.done)

init, construct, spin until done or shut down, catch KeyboardInterrupt and
ExternalShutdownException, and in ``finally`` destroy the node and ``rclpy.try_shutdown()``.
A node that is done (``until``) first waits until its readers have acknowledged its last
reliable messages (:func:`wait_for_acknowledgements`, at most 5 s).
A node that cannot start (a bad parameter, an unloadable model: ``ValueError``, ``OSError`` or
rclpy's ``ParameterException`` from its constructor) logs one FATAL line and the process exits
with 1, without a traceback.  :func:`run_nodes` does the same for several nodes in one process
and one executor (``nav_htm_composed``).  Their loop, :func:`spin_until`, is also the loop of
``bag_record`` and ``bag_play``: a signal in the middle of a callback ends it as a shutdown.
:func:`init_ros` is the ``rclpy.init`` of every executable: the command line's
``--params-file`` arguments are checked first (missing, unreadable, not YAML: a
:class:`~sensorimotor_common.cli.UsageError`, one line and exit 2 through
:func:`~sensorimotor_common.cli.entry_point`), and rcl's own refusal becomes one too.
"""
from __future__ import annotations

import sys
from typing import Callable

from sensorimotor_common.cli import check_ros_args, UsageError


def init_ros(args=None, context=None) -> None:
    """``rclpy.init(args=args, context=context)`` after :func:`check_ros_args` on the command
    line (``sys.argv`` when ``args`` is None); UsageError when either refuses it."""
    import rclpy
    check_ros_args(sys.argv if args is None else args)
    try:
        rclpy.init(args=args, context=context)
    except (RuntimeError, ValueError) as exc:   # rclpy's RCLError is a RuntimeError
        text = str(exc).split(', at ')[0].strip() or type(exc).__name__
        raise UsageError(f'bad ROS arguments: {text}') from None


def run_node(make_node: Callable[[], object], name: str, *, args=None,
             until: Callable[[object], bool] | None = None,
             on_exit: Callable[[object], None] | None = None,
             executor: Callable[[], object] | None = None) -> int:
    """Run one node until ``until(node)`` is true or the context shuts down; the exit code.

    ``on_exit(node)`` runs in ``finally`` before the node is destroyed (the context may be shut
    down by then: print rather than log there).  ``executor()`` makes the executor (default
    ``SingleThreadedExecutor``; e.g. :func:`events_executor`).
    """
    return run_nodes([make_node], name, args=args,
                     until=None if until is None else (lambda nodes: until(nodes[0])),
                     on_exit=None if on_exit is None else (lambda nodes: on_exit(nodes[0])),
                     executor=executor)


def run_until_done(make_node: Callable[[], object], name: str, done_message, *,
                   args=None) -> int:
    """:func:`run_node` for a node that ends itself: it runs until ``node.done``, and then
    ``done_message(node)`` is printed to stderr (not when it was stopped before)."""
    def on_exit(node):
        if node.done:
            print(done_message(node), file=sys.stderr, flush=True)
    return run_node(make_node, name, args=args, until=lambda node: node.done, on_exit=on_exit)


def print_summary(name: str) -> Callable[[object], None]:
    """An ``on_exit`` for :func:`run_node`: prints ``'<name> stopped: <node.summary()>.'`` to
    stderr (print, not the logger: the context may be shut down by then)."""
    def on_exit(node):
        print(f'{name} stopped: {node.summary()}.', file=sys.stderr, flush=True)
    return on_exit


def run_nodes(factories, name: str, *, args=None,
              link: Callable[[list], None] | None = None,
              until: Callable[[list], bool] | None = None,
              on_exit: Callable[[list], None] | None = None,
              executor: Callable[[], object] | None = None,
              node_names: tuple = ()) -> int:
    """:func:`run_node` for several nodes in one process and one executor (a composed
    process): ``factories`` make the nodes in order, then ``link(nodes)`` wires them
    together; ``until`` and ``on_exit`` get the list.  A node whose constructor refuses to
    start (as in :func:`run_node`) ends the process with 1; the nodes already made are
    destroyed.  ``node_names``: the registered names of the nodes made (a parameter name
    known to one of them is not unknown to the others:
    :func:`sensorimotor_common.parameters.shared_process`)."""
    import rclpy
    from rclpy.exceptions import ParameterException
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    from sensorimotor_common.parameters import shared_process

    init_ros(args)
    nodes = []
    try:
        try:
            with shared_process(node_names):
                for factory in factories:
                    nodes.append(factory())
            if link is not None:
                link(nodes)
        except (ValueError, OSError, ParameterException) as exc:
            rclpy.logging.get_logger(name).fatal(f'Cannot start: {exc}')
            for node in nodes:
                node.destroy_node()
            nodes = []
            return 1
        executor = (executor or SingleThreadedExecutor)()
        for node in nodes:
            executor.add_node(node)
        spin_until(executor, lambda: until is not None and until(nodes))
        if rclpy.ok():
            wait_for_acknowledgements(nodes)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if nodes:
            if on_exit is not None:
                on_exit(nodes)
            for node in nodes:
                node.destroy_node()
        rclpy.try_shutdown()
    return 0


def wait_for_acknowledgements(nodes, timeout: float = 5.0) -> bool:
    """Block until the matched readers of every reliable publisher of ``nodes`` have
    acknowledged what was published, at most ``timeout`` s in all; False (and a warning) when
    some did not.  A node that ends its process by itself calls this first: a process that
    exits right after its last publications can lose them (a lockstep bridge's last poses, a
    guide's last answer)."""
    import time

    from rclpy.duration import Duration
    deadline = time.monotonic() + timeout
    ok = True
    for node in nodes:
        for pub in list(node.publishers):
            left = max(0.0, deadline - time.monotonic())
            try:
                acked = pub.wait_for_all_acked(Duration(seconds=left))
            except Exception:  # noqa: BLE001 - a publisher destroyed meanwhile
                continue
            if not acked:
                ok = False
                node.get_logger().warning(f'{pub.topic_name}: not every reader acknowledged '
                                          'the last messages before the exit.')
    return ok


def spin_until(executor, done: Callable[[], bool], context=None) -> None:
    """Spin ``executor`` until ``done()`` or ``context`` (default: the global one) shuts
    down.  An exception a callback raises once the context is shut down (a SIGINT / SIGTERM
    in the middle of it: the callback's next rclpy call fails) ends the loop like the
    shutdown itself; any other exception propagates."""
    import rclpy

    while rclpy.ok(context=context) and not done():
        try:
            executor.spin_once(timeout_sec=0.1)
        except Exception:  # noqa: BLE001
            if rclpy.ok(context=context):
                raise
            return


def events_executor():
    """rclpy's EventsExecutor (C++ event queue), for ``run_node(..., executor=...)``: a
    callback costs tens of microseconds of executor time where ``SingleThreadedExecutor``
    rebuilds its wait set in Python on every turn (measured in nav_htm_benchmark: about
    1.5-2 ms less per online step at load 3.5)."""
    from rclpy.experimental import EventsExecutor
    return EventsExecutor()
