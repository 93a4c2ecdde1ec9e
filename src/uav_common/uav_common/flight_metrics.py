"""
The figures of one flight, defined once (pure: stdlib only).

``uav-mission``'s result (from what its watcher heard over DDS), ``uav-bag plot``'s
``metrics.json`` (from a bag) and ``uav-eval``'s records (from the lockstep loop) all take
their cross-track, command-step, flown-length and path-overhead figures from
:class:`FlightMetrics`, fed the same samples in the same order; so the three agree to the last
bit on the same flight (tests/ros/test_eval_replay.py checks 1e-6).

What a sample is:

- one **tracker command** per lockstep step before the flight's end (the monitor's event:
  goal, collision or timeout): the cross-track error y_e [m], counted unless the tracker has
  reached the end of its path, and the yaw-rate command omega [rad/s]. The simulator node
  publishes one odometry sample more, at the step that crossed the event, and the tracker
  answers it; the batch loop has ended there. ``end_time`` leaves that answer out;
- one **position** per odometry sample, from the first to the last (the flown length sums the
  chords between consecutive ones).
"""

import math

#: [s] stamps are integer nanoseconds; the batch's times are sums of the step: a command
#: stamped within this of the end event is at it.
STAMP_TOL = 1e-6


def max_step(values):
    """
    Return the largest |change| between consecutive finite values (None for fewer than two).

    Non-finite values are skipped (a step is taken between the finite neighbours).
    """
    v = [x for x in values if math.isfinite(x)]
    return max((abs(b - a) for a, b in zip(v, v[1:], strict=False)), default=None)


def flight_end(status, vehicle=''):
    """
    Return what a mission status says of a vehicle's end: (outcome, end_time, goal_distance).

    ``status`` is the mission status' values (``uav_sim/mission_status``: text, as the watcher
    hears them and a bag holds them); a fleet's vehicle reads its ``<vehicle>.`` keys.
    ``end_time`` [s] is the event time once the flight has ended (None while it runs or
    without one), ``goal_distance`` [m] None when absent or unreadable, ``outcome`` None
    without one. The one reading of the status that :class:`FlightMetrics`' callers share.
    """
    def key(name):
        return f'{vehicle}.{name}' if vehicle else name

    def num(name):
        try:
            return float(status[key(name)])
        except (KeyError, TypeError, ValueError):
            return None

    outcome = status.get(key('outcome'))
    end = num('event_time') if outcome not in (None, 'running') else None
    return outcome, end, num('goal_distance')


class FlightMetrics:
    """
    Accumulate one vehicle's flight and give its figures (:meth:`figures`).

    Feed it with :meth:`command` once per tracker command and :meth:`position` once per
    odometry sample, in time order.

    Parameters
    ----------
    end_time : float, optional
        The flight's end event [s] (the mission status' ``event_time``): commands stamped at or
        after it (to within :data:`STAMP_TOL`) are not counted.

    """

    def __init__(self, end_time=None):
        self.end_time = math.inf if end_time is None else float(end_time)
        self.ye_sum_sq = 0.0      # [m^2]
        self.ye_steps = 0
        self.ye_max = 0.0         # [m]
        self.max_command_step = None   # [rad/s]
        self.flown = 0.0          # [m]
        self._last_xy = None
        self._last_omega = None

    def command(self, t, y_e, omega, goal_reached=False):
        """
        Account for one tracker command.

        Parameters
        ----------
        t : float
            Its stamp [s] (the odometry's it answers).
        y_e : float
            Cross-track error [m]; not counted once ``goal_reached`` (the tracker holds the
            end of its path and y_e no longer measures tracking).
        omega : float
            Yaw-rate command [rad/s]; a non-finite one is skipped.
        goal_reached : bool
            The tracker reached the end of its path on this command.

        """
        if not t < self.end_time - STAMP_TOL:
            return
        if not goal_reached and math.isfinite(y_e):
            self.ye_sum_sq += y_e * y_e
            self.ye_steps += 1
            self.ye_max = max(self.ye_max, abs(y_e))
        if math.isfinite(omega):
            if self._last_omega is not None:
                step = abs(omega - self._last_omega)
                self.max_command_step = (step if self.max_command_step is None
                                         else max(self.max_command_step, step))
            self._last_omega = omega

    def position(self, x, y):
        """Account for one odometry position [m] (adds the chord from the previous one)."""
        if self._last_xy is not None:
            self.flown += math.hypot(x - self._last_xy[0], y - self._last_xy[1])
        self._last_xy = (x, y)

    @property
    def cross_track_rms(self):
        """RMS of the counted cross-track errors [m] (None before the first)."""
        return math.sqrt(self.ye_sum_sq / self.ye_steps) if self.ye_steps else None

    def figures(self, nominal_length=None, goal_distance=None, reached=False):
        """
        Return the flight's figures as a dict (the result and record keys).

        Parameters
        ----------
        nominal_length : float, optional
            Length of the first planned path [m].
        goal_distance : float, optional
            Distance from the last position to the goal centre [m].
        reached : bool
            The goal was reached; ``overhead`` is None otherwise.

        Returns
        -------
        dict
            ``cross_track_rms_m``, ``cross_track_max_m`` (None before the first counted
            command), ``cross_track_sum_sq``, ``cross_track_steps``, ``max_command_step``
            [rad/s], ``flown_length_m``, ``nominal_length_m`` and ``overhead``:
            (flown + goal_distance) / nominal - 1.

        """
        overhead = None
        if reached and nominal_length and goal_distance is not None:
            overhead = (self.flown + goal_distance) / nominal_length - 1.0
        return {
            'cross_track_rms_m': self.cross_track_rms,
            'cross_track_max_m': self.ye_max if self.ye_steps else None,
            'cross_track_sum_sq': self.ye_sum_sq, 'cross_track_steps': self.ye_steps,
            'max_command_step': self.max_command_step,
            'flown_length_m': self.flown, 'nominal_length_m': nominal_length,
            'overhead': overhead,
        }
