"""sim_bridge.mpc.law."""
