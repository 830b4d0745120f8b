"""The seed's execution protocol in ROS 2 (issue #4, seed §4): a node that publishes each
robot's current waypoint (geometry_msgs/PoseStamped on ``/<name>/goal``), listens to its
pose (``/<name>/pose``, as Crazyswarm2 publishes it) and moves the fleet on to the next
waypoint when every robot has reported, after the waypoint was sent, a position within
the tolerance (`paretoswarm.execution.protocol`).

With ``mode="adg"`` the node runs the action dependency graph instead (`ADGNodeExecutor`):
each robot's goal is the end of its longest straight run of released moves, and a move is
done when the robot's pose has passed its end cell (within the tolerance); robots wait only
for the robots they depend on.

The logic lives in `WaypointExecutor` and `ADGNodeExecutor`, which talk to a small transport interface; the
rclpy transport is imported only when the node runs (rclpy comes with a ROS 2
installation, not from PyPI), and the tests drive the executor with a fake one. Report
stamps are the poses' header stamps, compared with the node's clock: run with synchronized
clocks (one machine, or ``use_sim_time`` in simulation).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from ..errors import InvalidInputError
from ..plan import Plan
from .adg import build_adg
from .adg_executor import ADGExecutor
from .protocol import WaypointProtocol
from .trajectory import time_parametrize


class Transport(Protocol):
    def now(self) -> float:
        """Seconds on the clock the pose stamps use."""
        ...

    def publish_goal(self, robot: str, position: np.ndarray) -> None: ...


class WaypointExecutor:
    """Runs the protocol for ``plan`` over ``transport``."""

    def __init__(self, plan: Plan, transport: Transport, tolerance: float = 0.15) -> None:
        traj = time_parametrize(plan)
        self.names = traj.names
        self.transport = transport
        self.protocol = WaypointProtocol(traj.waypoints, tolerance)

    @property
    def done(self) -> bool:
        return self.protocol.done

    @property
    def waypoint(self) -> int:
        return self.protocol.k

    def publish(self) -> None:
        """Send every robot its current waypoint (again, for late subscribers)."""
        for name, goal in zip(self.names, self.protocol.setpoints(), strict=True):
            self.transport.publish_goal(name, goal)

    def start(self) -> None:
        self.protocol.send(self.transport.now())
        self.publish()

    def on_pose(self, name: str, position, stamp: float) -> None:
        """A pose report of robot ``name`` measured at ``stamp``; unknown names are ignored."""
        if name not in self.names:
            return
        if self.protocol.report(self.names.index(name), position, stamp):
            self.protocol.send(self.transport.now())
            self.publish()


class ADGNodeExecutor:
    """Runs the dependency graph of ``plan`` over ``transport`` (same interface as
    `WaypointExecutor`)."""

    def __init__(self, plan: Plan, transport: Transport, tolerance: float = 0.15) -> None:
        self.executor = ADGExecutor(build_adg(plan))
        self.names = list(self.executor.adg.names)
        self.transport = transport
        self.tolerance = float(tolerance)
        self.leg_end = [int(k) for k in self.executor.at]  # visit each robot is sent to

    @property
    def done(self) -> bool:
        return self.executor.done

    def publish(self) -> None:
        for r, name in enumerate(self.names):
            self.transport.publish_goal(name, self.executor.position(r, self.leg_end[r]))

    def start(self) -> None:
        self._release()
        self.publish()

    def _release(self) -> None:
        """Send every robot that may move further the end of its straight run."""
        ex = self.executor
        for r in range(len(self.names)):
            k = int(ex.at[r])
            if self.leg_end[r] > k:  # moving: extend the run while it stays straight
                cells = ex.adg.cells[r]
                direction = cells[k + 1] - cells[k]
                end = self.leg_end[r]
                while (
                    end < ex.count[r] and np.array_equal(cells[end + 1] - cells[end], direction) and ex.released(r, end)
                ):
                    end += 1
                if end != self.leg_end[r]:
                    self.leg_end[r] = end
                    self.transport.publish_goal(self.names[r], ex.position(r, end))
            else:
                end = ex.next_leg(r)
                if end is not None:
                    self.leg_end[r] = end
                    self.transport.publish_goal(self.names[r], ex.position(r, end))

    def on_pose(self, name: str, position, stamp: float) -> None:
        """A pose of robot ``name``: completes the moves whose end cell it has passed."""
        del stamp  # progress is judged on the pose itself; goals carry no step to be stale for
        if name not in self.names:
            return
        r, ex = self.names.index(name), self.executor
        p = np.asarray(position, dtype=float)
        moved = False
        while ex.at[r] < self.leg_end[r]:
            a, b = ex.position(r), ex.position(r, int(ex.at[r]) + 1)
            u = (b - a) / np.linalg.norm(b - a)
            along = float((p - b) @ u)
            across = float(np.linalg.norm((p - b) - along * u))
            if along < -self.tolerance or across > self.tolerance:
                break
            ex.complete(r)
            moved = True
        if moved:
            self._release()


def run_node(
    plan: Plan, tolerance: float = 0.15, frame: str = "world", rate_hz: float = 10.0, mode: str = "protocol"
) -> None:
    """Run the executor as a ROS 2 node until the plan is done or the node is stopped."""
    try:
        import rclpy
        from geometry_msgs.msg import PoseStamped
    except ImportError:
        raise InvalidInputError(
            "rclpy is not available: source a ROS 2 installation (e.g. /opt/ros/jazzy/setup.bash) first"
        ) from None
    rclpy.init()
    node = rclpy.create_node("paretoswarm_executor")

    class RosTransport:
        def __init__(self) -> None:
            self.publishers = {}

        def now(self) -> float:
            return node.get_clock().now().nanoseconds * 1e-9

        def publish_goal(self, robot: str, position: np.ndarray) -> None:
            if robot not in self.publishers:
                self.publishers[robot] = node.create_publisher(PoseStamped, f"/{robot}/goal", 10)
            msg = PoseStamped()
            msg.header.stamp = node.get_clock().now().to_msg()
            msg.header.frame_id = frame
            msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(v) for v in position)
            msg.pose.orientation.w = 1.0
            self.publishers[robot].publish(msg)

    executor = (ADGNodeExecutor if mode == "adg" else WaypointExecutor)(plan, RosTransport(), tolerance)

    def listener(name):
        def callback(msg) -> None:
            p = msg.pose.position
            stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            executor.on_pose(name, (p.x, p.y, p.z), stamp)

        return callback

    for name in executor.names:
        node.create_subscription(PoseStamped, f"/{name}/pose", listener(name), 10)
    executor.start()
    node.create_timer(1.0 / rate_hz, executor.publish)
    try:
        while rclpy.ok() and not executor.done:
            rclpy.spin_once(node, timeout_sec=0.1)
    finally:
        node.destroy_node()
        rclpy.shutdown()
