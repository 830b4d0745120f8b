"""From a plan to motion: timing (trajectory), the continuous-time check (safety), the
waypoint protocol, the simulator and the ROS 2 node. Modules are imported by name; this
package imports nothing on its own so that importing one of them stays cheap."""
