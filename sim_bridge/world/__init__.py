"""sim_bridge.world."""
