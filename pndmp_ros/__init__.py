"""pndmp_ros."""
