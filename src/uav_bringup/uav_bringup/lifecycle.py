"""
``uav-mission`` as the lifecycle manager of its nodes (issue 14), as Nav2's lifecycle_manager is.

The four nodes are lifecycle nodes (:mod:`uav_common.managed_ros`) started with
``autostart:=false``. The manager asks every node for its state, configures those that are
unconfigured, then activates those that are inactive (each step to all nodes at once, in the
mission's order), and on the way out deactivates and cleans up every node still alive. A
transition a node refuses is reported with the node's reason, which the node logs as
``<transition> failed: <reason>``.
"""

import time

#: Labels of the lifecycle_msgs/msg/Transition ids the manager uses.
TRANSITIONS = {'configure': 1, 'cleanup': 2, 'activate': 3, 'deactivate': 4}
#: The state a node must be in for each transition to apply, and the state it ends in.
FROM_STATE = {'configure': 'unconfigured', 'activate': 'inactive', 'deactivate': 'active',
              'cleanup': 'inactive'}
TO_STATE = {'configure': 'inactive', 'activate': 'active', 'deactivate': 'inactive',
            'cleanup': 'unconfigured'}
#: [s] a request unanswered for this long is withdrawn (and the node's state asked)
ATTEMPT_S = 3.0


class LifecycleManager:
    """
    Drive the lifecycle of managed nodes through their standard services.

    Parameters
    ----------
    node : rclpy.node.Node
        The node the service clients live on (the orchestrator's own).
    spin_once : callable
        ``spin_once(timeout)`` spins that node's executor once; the manager spins through it
        while it waits, so the node's other callbacks go on.

    """

    def __init__(self, node, spin_once):
        self._node, self._spin = node, spin_once
        self._clients = {}

    def _pair(self, fqn):
        from lifecycle_msgs.srv import ChangeState, GetState

        if fqn not in self._clients:
            self._clients[fqn] = (self._node.create_client(GetState, f'{fqn}/get_state'),
                                  self._node.create_client(ChangeState, f'{fqn}/change_state'))
        return self._clients[fqn]

    def _wait(self, futures, deadline):
        while time.monotonic() < deadline and not all(f.done() for f in futures.values()):
            self._spin(0.01)

    def _ready(self, fqns, deadline, which):
        """Return the nodes whose service ``which`` (0 get_state, 1 change_state) is up."""
        pending = list(fqns)
        while True:
            pending = [f for f in pending if not self._pair(f)[which].service_is_ready()]
            if not pending or time.monotonic() >= deadline:
                return [f for f in fqns if f not in pending]
            self._spin(0.02)

    def _ask(self, fqns, which, request, deadline, resend):
        """
        Send ``request()`` to each node's service and return {fqn: response} of those answered.

        A request unanswered after ATTEMPT_S is withdrawn and, with ``resend`` (a query such as
        get_state), sent again until the deadline: a server whose response writer has not
        matched the client's reader yet drops the response (ros2/rmw_fastrtps#467,
        tests/ros/conftest.py's Probe.call). A transition is sent once (``resend`` false): its
        caller judges a lost answer by the node's state, never by sending it again blindly.
        """
        ready = self._ready(fqns, deadline, which)
        answers = {}
        pending = list(ready)
        while pending and time.monotonic() < deadline:
            futures = {f: self._pair(f)[which].call_async(request()) for f in pending}
            self._wait(futures, min(deadline, time.monotonic() + ATTEMPT_S))
            for f, fut in futures.items():
                if fut.done() and fut.result() is not None:
                    answers[f] = fut.result()
                elif not fut.done():
                    self._pair(f)[which].remove_pending_request(fut)
            pending = [f for f in pending if f not in answers]
            if not resend:
                break
        return answers

    def states(self, fqns, timeout=10.0):
        """Return {fqn: state label, or None when the node did not answer within timeout}."""
        from lifecycle_msgs.srv import GetState

        answers = self._ask(fqns, 0, GetState.Request, time.monotonic() + timeout, resend=True)
        out = dict.fromkeys(fqns)
        for f, resp in answers.items():
            out[f] = resp.current_state.label
        return out

    def change(self, fqns, transition, timeout=10.0):
        """
        Apply ``transition`` to every node of ``fqns`` at once.

        Returns {fqn: True (done), False (refused by the node), or None (no answer within
        ``timeout``: its services are not up, or it did not reply)}. A transition whose
        answer did not come is judged by the node's state (asked again): already in the
        transition's goal state is done, still in its start state is asked again.
        """
        from lifecycle_msgs.msg import Transition
        from lifecycle_msgs.srv import ChangeState

        def request():
            req = ChangeState.Request()
            req.transition = Transition(id=TRANSITIONS[transition], label=transition)
            return req

        deadline = time.monotonic() + timeout
        out = dict.fromkeys(fqns)
        pending = list(fqns)
        while pending and time.monotonic() < deadline:
            for f, resp in self._ask(pending, 1, request, deadline, resend=False).items():
                out[f] = bool(resp.success)
            lost = [f for f in pending if out[f] is None]
            if not lost:
                break
            now = self.states(lost, max(0.1, deadline - time.monotonic()))
            for f in lost:
                if now[f] == TO_STATE[transition]:
                    out[f] = True
                elif now[f] != FROM_STATE[transition]:
                    out[f] = False if now[f] is not None else None
            pending = [f for f in lost if now[f] == FROM_STATE[transition]]
        return out

    def bring_up(self, fqns, timeout):
        """
        Configure, then activate, the nodes that are not active yet.

        Returns None when every node is active, else (fqn, transition, answer) of the first
        node that refused (answer False) or did not answer (None).
        """
        deadline = time.monotonic() + timeout
        states = self.states(fqns, max(0.1, deadline - time.monotonic()))
        for fqn, state in states.items():
            if state is None:
                return fqn, 'get_state', None
        for transition, before in (('configure', 'unconfigured'), ('activate', 'inactive')):
            todo = [f for f in fqns if states[f] == before]
            if not todo:
                continue
            done = self.change(todo, transition, max(0.1, deadline - time.monotonic()))
            for fqn in todo:
                if not done[fqn]:
                    return fqn, transition, done[fqn]
                states[fqn] = 'inactive' if transition == 'configure' else 'active'
        return None

    def bring_down(self, fqns, timeout=3.0):
        """Deactivate the active nodes, then clean up the inactive ones; {fqn: final state}."""
        deadline = time.monotonic() + timeout
        states = self.states(fqns, min(1.0, timeout))
        for transition, before, after in (('deactivate', 'active', 'inactive'),
                                          ('cleanup', 'inactive', 'unconfigured')):
            todo = [f for f in fqns if states[f] == before]
            if todo:
                done = self.change(todo, transition, max(0.1, deadline - time.monotonic()))
                for f in todo:
                    if done[f]:
                        states[f] = after
        return states
