"""sim_bridge.cli."""
