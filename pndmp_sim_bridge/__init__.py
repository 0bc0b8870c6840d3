"""pndmp_sim_bridge."""
