"""sim_bridge.eval."""
