"""
The lifecycle base of the stack's four nodes (issue 14): managed nodes, as Nav2's are.

Every node is an ``rclpy.lifecycle.LifecycleNode`` with the standard lifecycle services
(``~/change_state``, ``~/get_state``, ...). What each transition does is the same for the four:

- **configure**: declare and check the parameters, build the node's pure core and create its
  publishers (lifecycle publishers: they publish nothing until the node is active). A value
  out of range, a parameter the node does not have, or a core that refuses its configuration
  fails the transition; the reason is logged (``configure failed: ...``) and kept in
  :attr:`ManagedNode.failure`, and the node stays unconfigured.
- **activate**: the publishers are enabled, then the node creates its subscriptions and
  timers (the topics it reads live only while it is active) and does its first work (the
  planner's first plan, the simulator's wait for its subscribers).
- **deactivate**: every subscription and timer goes; the publishers are disabled.
- **cleanup**: the publishers and the core go; a new configure reads the parameters again.

**The bond.** With ``heartbeat_timeout`` > 0 (a read-only parameter, default 0: off; uav-mission
sets it) the node watches the manager's heartbeat on ``/uav_mission/heartbeat``: once it has
heard one, a silence longer than the timeout (a frozen, stopped or lost orchestrator, which the
parent-death signal does not cover) makes the node log why and end its process with exit status
3, as Nav2's bond ends a node whose manager is gone; so does hearing none within
FIRST_BEAT_GRACE_S (30 s, or the timeout if longer) of its start.

``autostart`` (a read-only parameter every node has, default true) makes the node configure and
activate itself in its constructor, so it works on its own and in tests; a refused configure
then raises :class:`~uav_common.node_main_ros.NodeStartError` (exit status 2). ``uav-mission``
starts its nodes with ``autostart:=false`` and is their lifecycle manager: it configures them
all, activates them all, and deactivates and cleans them up on the way out.
"""

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn

from uav_common.node_main_ros import NodeStartError

#: The parameter every managed node has besides its schema.
AUTOSTART = 'autostart'
AUTOSTART_DOC = ('configure and activate at start (true), or wait for a lifecycle manager '
                 '(false: uav-mission starts its nodes so)')
HEARTBEAT_TIMEOUT = 'heartbeat_timeout'
HEARTBEAT_DOC = ("[s] wall time without the manager's heartbeat (/uav_mission/heartbeat) after "
                 'which the node ends its process (exit status 3); 0: not watched')
#: [s] how often the heartbeat is checked
HEARTBEAT_CHECK_S = 0.25
#: [s] the first heartbeat may take this long (discovery on a loaded machine), or the timeout
FIRST_BEAT_GRACE_S = 30.0


class ManagedNode(LifecycleNode):
    """
    A lifecycle node whose subclasses say what configure and activate do.

    Subclasses implement :meth:`_configure` (parameters, core, publishers through
    ``create_lifecycle_publisher``) and :meth:`_activate` (subscriptions, timers, first work);
    :meth:`_deactivate` and :meth:`_cleanup` may add what is theirs. Every subscription and
    timer created while the node is configured is destroyed on deactivate, every lifecycle
    publisher on cleanup; parameter callbacks are registered once (:meth:`_watch_parameters`).
    """

    def __init__(self, node_name, autostart=None, **node_options):
        self._lc_tracking = False    # True from configure to cleanup: entities are the node's
        super().__init__(node_name, **node_options)
        self.failure = ''            # reason of the last transition that failed
        self._lc_live = []           # subscriptions and timers of the configured node
        self._lc_publishers = []     # lifecycle publishers made in configure
        self._lc_param_callbacks = False
        value = self.declare_parameter(
            AUTOSTART, True, ParameterDescriptor(description=AUTOSTART_DOC,
                                                 read_only=True)).value
        self.orphaned = ''           # why the node ends itself (the manager's heartbeat stopped)
        self._beat = None            # steady time of the last heartbeat heard
        self._watch_heartbeat()
        if autostart is None:
            autostart = value
        if not isinstance(autostart, bool):
            raise NodeStartError(f'{AUTOSTART}={autostart!r} must be true or false')
        if autostart:
            for step in (self.trigger_configure, self.trigger_activate):
                if step() != TransitionCallbackReturn.SUCCESS:
                    reason = self.failure or 'the node refused to start'
                    self.destroy_node()
                    raise NodeStartError(reason)

    def _watch_heartbeat(self):
        from rcl_interfaces.msg import FloatingPointRange
        from rclpy.clock import Clock, ClockType
        from std_msgs.msg import Header

        from uav_common import topics
        from uav_common.qos_ros import STATE_QOS

        timeout = self.declare_parameter(
            HEARTBEAT_TIMEOUT, 0.0, ParameterDescriptor(
                description=HEARTBEAT_DOC, read_only=True, floating_point_range=[
                    FloatingPointRange(from_value=0.0, to_value=3600.0)])).value
        if not timeout > 0.0:
            return
        steady = Clock(clock_type=ClockType.STEADY_TIME)

        def now():
            return steady.now().nanoseconds * 1e-9

        def on_beat(_msg):
            if self._beat is None:
                self.get_logger().info(f'bond: first heartbeat of the lifecycle manager heard '
                                       f'(heartbeat_timeout {timeout:g} s)')
            self._beat = now()

        started = now()

        def check():
            if self.orphaned:
                return
            if self._beat is not None and now() - self._beat > timeout:
                self.orphaned = (f'no heartbeat of the lifecycle manager on {topics.HEARTBEAT} '
                                 f'for {now() - self._beat:.1f} s (heartbeat_timeout '
                                 f'{timeout:g} s): ending')
            elif self._beat is None and now() - started > max(timeout, FIRST_BEAT_GRACE_S):
                self.orphaned = (f'no heartbeat of the lifecycle manager on {topics.HEARTBEAT} '
                                 f'since the start, {now() - started:.1f} s ago: ending')
            if self.orphaned:
                self.get_logger().error(self.orphaned)
        # created before any configure: the bond holds in every lifecycle state
        self.create_subscription(Header, topics.HEARTBEAT, on_beat, STATE_QOS)
        self.create_timer(HEARTBEAT_CHECK_S, check, clock=steady)

    # -- what subclasses implement ------------------------------------------------------------

    def _configure(self):
        """Declare and check parameters, build the core, create publishers; raise if refused."""

    def _activate(self):
        """Create subscriptions and timers and start working."""

    def _deactivate(self):
        """Stop what is the subclass's own beyond its subscriptions and timers."""

    def _cleanup(self):
        """Drop the core (the publishers are destroyed by the base)."""

    # -- entities -----------------------------------------------------------------------------

    def _watch_parameters(self, check, apply):
        """Register the parameter callbacks (once, however often the node is configured)."""
        if not self._lc_param_callbacks:
            self.add_on_set_parameters_callback(check)
            self.add_post_set_parameters_callback(apply)
            self._lc_param_callbacks = True

    def create_lifecycle_publisher(self, *args, **kwargs):
        pub = super().create_lifecycle_publisher(*args, **kwargs)
        self._lc_publishers.append(pub)
        return pub

    def create_subscription(self, *args, **kwargs):
        sub = super().create_subscription(*args, **kwargs)
        if self._lc_tracking:
            self._lc_live.append(sub)
        return sub

    def create_timer(self, *args, **kwargs):
        timer = super().create_timer(*args, **kwargs)
        if self._lc_tracking:
            self._lc_live.append(timer)
        return timer

    def _lc_drop_live(self):
        for entity in self._lc_live:
            try:
                if hasattr(entity, 'timer_period_ns'):
                    entity.cancel()
                    self.destroy_timer(entity)
                else:
                    self.destroy_subscription(entity)
            except Exception:  # noqa: BLE001 - an entity already destroyed: nothing to drop
                pass
        self._lc_live = []

    def _lc_drop_publishers(self):
        for pub in self._lc_publishers:
            try:
                self.destroy_lifecycle_publisher(pub)
            except Exception:  # noqa: BLE001 - already destroyed
                pass
        self._lc_publishers = []

    # -- transitions --------------------------------------------------------------------------

    def _lc_refuse(self, transition, err):
        self.failure = str(err) or type(err).__name__
        self.get_logger().error(f'{transition} failed: {self.failure}')
        return TransitionCallbackReturn.FAILURE

    def on_configure(self, state):
        self.failure = ''
        self._lc_tracking = True
        try:
            self._configure()
        except Exception as err:  # noqa: BLE001 - the reason is the transition's answer
            self._lc_drop_live()
            self._lc_drop_publishers()
            self._lc_tracking = False
            return self._lc_refuse('configure', err)
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state):
        ret = super().on_activate(state)
        if ret != TransitionCallbackReturn.SUCCESS:
            return ret
        try:
            self._activate()
        except Exception as err:  # noqa: BLE001
            self._lc_drop_live()
            super().on_deactivate(state)
            return self._lc_refuse('activate', err)
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state):
        self._lc_drop_live()
        try:
            self._deactivate()
        except Exception as err:  # noqa: BLE001
            self.get_logger().warning(f'deactivate: {err}')
        return super().on_deactivate(state)

    def on_cleanup(self, state):
        self._lc_drop_live()
        self._lc_drop_publishers()
        self._lc_tracking = False
        try:
            self._cleanup()
        except Exception as err:  # noqa: BLE001
            self.get_logger().warning(f'cleanup: {err}')
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state):
        self._lc_drop_live()
        self._lc_drop_publishers()
        return TransitionCallbackReturn.SUCCESS

    def destroy_node(self):
        """
        Destroy the node and its lifecycle state machine.

        rclpy's LifecycleNode (Jazzy) leaves its state machine alive, which holds the node's
        handle: the destroyed node stayed in the ROS graph for as long as the Python object
        lived (measured: a node destroyed in a test process was still listed by the next
        mission's graph check, which then refused to start: "nodes seen twice").
        """
        super().destroy_node()
        machine = getattr(self, '_state_machine', None)
        if machine is not None:
            machine.destroy_when_not_in_use()

    @property
    def lifecycle_state(self):
        """Return the label of the current lifecycle state ('unconfigured', 'active', ...)."""
        return self._state_machine.current_state[1]
